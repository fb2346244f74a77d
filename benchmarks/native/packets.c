/* The native limit of the packets backend: the same scene, the same rays
 * (built per lane from the camera's affine unprojection, in pixel tiles of
 * the packet's width: 4x4 for 16 lanes, 4x2 for 8, 2x2 for 4) and the same
 * rtcIntersect4/8/16 calls as projrender/tracing/packets.py, from C.
 * Built and run by benchmarks/bench_tracer.py against the Embree library the
 * embreex wheel ships; the few declarations needed are written out here
 * (Embree 4's include/embree4/rtcore*.h layouts), so no headers are needed.
 *
 * usage: packets SCENE.bin WIDTH HEIGHT THREADS REPEATS LANES
 * SCENE.bin: int32 mesh count; per mesh int32 nv, nf, float32 v[nv*3], uint32 f[nf*3];
 *            then float32 bases[18] (c0, ax, ay, dc, dax, day), float32 xs[W], ys[H].
 * prints: best seconds for all W*H rays, and the hit count. */
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef void *RTCDevice, *RTCScene, *RTCGeometry;
RTCDevice rtcNewDevice(const char *);
RTCScene rtcNewScene(RTCDevice);
void rtcSetSceneFlags(RTCScene, int);
void rtcCommitScene(RTCScene);
RTCGeometry rtcNewGeometry(RTCDevice, int);
void rtcSetSharedGeometryBuffer(RTCGeometry, int, unsigned, int, const void *, size_t, size_t, size_t);
void rtcCommitGeometry(RTCGeometry);
unsigned rtcAttachGeometry(RTCScene, RTCGeometry);
void rtcReleaseGeometry(RTCGeometry);
typedef void (*Intersect)(const int *, RTCScene, void *, void *);
void rtcIntersect4(const int *, RTCScene, void *, void *);
void rtcIntersect8(const int *, RTCScene, void *, void *);
void rtcIntersect16(const int *, RTCScene, void *, void *);

typedef struct { uint32_t flags, feature_mask; void *context, *filter, *intersect; float pad[4]; } Args;
typedef struct { RTCScene scene; Args *args; const float *b, *xs, *ys; int w, r0, r1, lanes; Intersect isect; long hits; } Job;

static void *run(void *p) {
    Job *j = p;
    float __attribute__((aligned(64))) ray[1024];
    uint32_t *word = (uint32_t *)ray;
    int __attribute__((aligned(64))) valid[16];
    const float *b = j->b;
    const int n = j->lanes, tw = n == 4 ? 2 : 4, th = n / tw;  /* field f of lane k: word f * n + k */
    long hits = 0;
    for (int tr = j->r0; tr < j->r1; tr += th)
        for (int tc = 0; tc < j->w; tc += tw) {
            for (int k = 0; k < n; k++) {
                int row = tr + k / tw, col = tc + k % tw;
                valid[k] = (row < j->r1 && col < j->w) ? -1 : 0;
                if (!valid[k]) continue;
                float x = j->xs[col], y = j->ys[row];
                for (int a = 0; a < 3; a++) {
                    ray[n * a + k] = b[a] + x * b[3 + a] + y * b[6 + a];
                    ray[n * (4 + a) + k] = b[9 + a] + x * b[12 + a] + y * b[15 + a];
                }
                ray[n * 3 + k] = 0.0f; ray[n * 7 + k] = 0.0f; ray[n * 8 + k] = 1.0f;
                word[n * 9 + k] = 0xFFFFFFFFu; word[n * 10 + k] = 0; word[n * 11 + k] = 0;
                word[n * 18 + k] = 0xFFFFFFFFu;
            }
            j->isect(valid, j->scene, ray, j->args);
            for (int k = 0; k < n; k++) hits += valid[k] && word[n * 18 + k] != 0xFFFFFFFFu;
        }
    j->hits = hits;
    return NULL;
}

static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }

int main(int argc, char **argv) {
    if (argc != 7) { fprintf(stderr, "usage: packets SCENE.bin W H THREADS REPEATS LANES\n"); return 2; }
    FILE *f = fopen(argv[1], "rb");
    int w = atoi(argv[2]), h = atoi(argv[3]), threads = atoi(argv[4]), repeats = atoi(argv[5]), meshes;
    int lanes = atoi(argv[6]);
    Intersect isect = lanes == 4 ? rtcIntersect4 : lanes == 8 ? rtcIntersect8 : rtcIntersect16;
    if (lanes != 4 && lanes != 8 && lanes != 16) { fprintf(stderr, "LANES: 4, 8 or 16\n"); return 2; }
    RTCDevice dev = rtcNewDevice(NULL);
    RTCScene scene = rtcNewScene(dev);
    rtcSetSceneFlags(scene, 1 << 2);  /* robust, as projrender */
    if (fread(&meshes, 4, 1, f) != 1) return 1;
    for (int m = 0; m < meshes; m++) {
        int nv, nf;
        if (fread(&nv, 4, 1, f) != 1 || fread(&nf, 4, 1, f) != 1) return 1;
        float *v = calloc((size_t)nv * 3 + 4, 4);
        uint32_t *ix = malloc((size_t)nf * 12);
        if (fread(v, 12, nv, f) != (size_t)nv || fread(ix, 12, nf, f) != (size_t)nf) return 1;
        RTCGeometry g = rtcNewGeometry(dev, 0);
        rtcSetSharedGeometryBuffer(g, 1, 0, 0x9003, v, 0, 12, nv);
        rtcSetSharedGeometryBuffer(g, 0, 0, 0x5003, ix, 0, 12, nf);
        rtcCommitGeometry(g); rtcAttachGeometry(scene, g); rtcReleaseGeometry(g);
    }
    rtcCommitScene(scene);
    float b[18], *xs = malloc(4 * w), *ys = malloc(4 * h);
    if (fread(b, 4, 18, f) != 18 || fread(xs, 4, w, f) != (size_t)w || fread(ys, 4, h, f) != (size_t)h) return 1;
    Args args = {1u << 16, 0xFFFFFFFFu, NULL, NULL, NULL, {0}};  /* coherent, as projrender */
    Job jobs[64]; pthread_t tid[64];
    double best = 1e30; long hits = 0;
    for (int r = 0; r < repeats; r++) {
        double t0 = now();
        int th = lanes == 4 ? 2 : lanes / 4;
        int per = ((h + threads - 1) / threads + th - 1) / th * th;  /* whole tiles per thread */
        for (int i = 0; i < threads; i++) {
            int r0 = i * per, r1 = (i + 1) * per < h ? (i + 1) * per : h;
            jobs[i] = (Job){scene, &args, b, xs, ys, w, r0 < h ? r0 : h, r1, lanes, isect, 0};
            pthread_create(&tid[i], NULL, run, &jobs[i]);
        }
        hits = 0;
        for (int i = 0; i < threads; i++) { pthread_join(tid[i], NULL); hits += jobs[i].hits; }
        double t = now() - t0;
        if (t < best) best = t;
    }
    printf("%.9f %ld\n", best, hits);
    return 0;
}
