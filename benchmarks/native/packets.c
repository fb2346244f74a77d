/* The native limit of the packets backend: the same scene, the same rays
 * (built per lane from the camera's affine unprojection, in pixel tiles of
 * the packet's width: 4x4 for 16 lanes, 4x2 for 8, 2x2 for 4) and the same
 * rtcIntersect4/8/16 calls as projrender/tracing/packets.py, from C.
 * Built and run by benchmarks/bench_tracer.py against the Embree library the
 * embreex wheel ships; the few declarations needed are written out here
 * (Embree 4's include/embree4/rtcore*.h layouts), so no headers are needed.
 *
 * Two loops (WORK): 0 intersects and counts hits only; 1 does what the
 * backend's trace_pixels and bench_tracer's harness do with each ray as
 * well: the lanes' directions kept, the possible edge ties (smallest
 * barycentric <= 1e-6) traced again with rtcIntersect1, each lane's t, ids
 * and Ng written out (inf and -1 where missed) in bands of BAND_RAYS, and
 * each band's t (as double) and ids copied into frame-sized arrays.
 *
 * usage: packets SCENE.bin WIDTH HEIGHT THREADS REPEATS LANES WORK [HITS.bin]
 * SCENE.bin: int32 mesh count; per mesh int32 nv, nf, float32 v[nv*3], uint32 f[nf*3];
 *            then float32 bases[18] (c0, ax, ay, dc, dax, day), float32 xs[W], ys[H].
 * HITS.bin (WORK 1): the last repeat's frame arrays, float64 t[W*H], int32 geom[W*H], prim[W*H].
 * prints: best seconds for all W*H rays, and the hit count. */
#include <math.h>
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
void rtcIntersect1(RTCScene, void *, void *);

#define BAND_RAYS 65536  /* projrender's CHUNK_RAYS: a band of whole rows of about this many pixels */
#define TIE 1e-6f        /* projrender's EDGE_TIE_BARYCENTRIC */

typedef struct { uint32_t flags, feature_mask; void *context, *filter, *intersect; float pad[4]; } Args;
typedef struct { RTCScene scene; Args *args; const float *b, *xs, *ys; int w, r0, r1, lanes, work; Intersect isect;
                 double *frame_t; int32_t *frame_geom, *frame_prim; long hits; } Job;

/* One ray of a packet traced again alone (RTCRayHit: the same fields, one word each). */
static void retrace(RTCScene scene, float *ray, uint32_t *word, int n, int k) {
    float __attribute__((aligned(16))) one[64] = {0};
    uint32_t *w1 = (uint32_t *)one;
    for (int a = 0; a < 3; a++) { one[a] = ray[n * a + k]; one[4 + a] = ray[n * (4 + a) + k]; }
    one[8] = 1.0f; w1[9] = 0xFFFFFFFFu; w1[18] = 0xFFFFFFFFu;
    rtcIntersect1(scene, one, NULL);
    ray[n * 8 + k] = one[8];
    for (int a = 0; a < 3; a++) ray[n * (12 + a) + k] = one[12 + a];
    word[n * 17 + k] = w1[17]; word[n * 18 + k] = w1[18];
}

static void *run(void *p) {
    Job *j = p;
    float __attribute__((aligned(64))) ray[1024];
    uint32_t *word = (uint32_t *)ray;
    int __attribute__((aligned(64))) valid[16];
    const float *b = j->b;
    const int n = j->lanes, tw = n == 4 ? 2 : 4, th = n / tw;  /* field f of lane k: word f * n + k */
    long hits = 0;
    const int band_rows = BAND_RAYS / j->w > 0 ? BAND_RAYS / j->w : 1;
    const size_t band_n = (size_t)band_rows * j->w;
    float *t_out = NULL, *ng_out = NULL, *dir_out = NULL;
    int32_t *geom_out = NULL, *prim_out = NULL;
    if (j->work) {
        t_out = malloc(4 * band_n); ng_out = malloc(12 * band_n); dir_out = malloc(12 * band_n);
        geom_out = malloc(4 * band_n); prim_out = malloc(4 * band_n);
    }
    for (int b0 = j->r0; b0 < j->r1; b0 += band_rows) {
      const int b1 = b0 + band_rows < j->r1 ? b0 + band_rows : j->r1;
      for (int tr = b0; tr < b1; tr += th)
        for (int tc = 0; tc < j->w; tc += tw) {
            for (int k = 0; k < n; k++) {
                int row = tr + k / tw, col = tc + k % tw;
                valid[k] = (row < b1 && col < j->w) ? -1 : 0;
                if (!valid[k]) continue;
                float x = j->xs[col], y = j->ys[row];
                for (int a = 0; a < 3; a++) {
                    ray[n * a + k] = b[a] + x * b[3 + a] + y * b[6 + a];
                    ray[n * (4 + a) + k] = b[9 + a] + x * b[12 + a] + y * b[15 + a];
                }
                ray[n * 3 + k] = 0.0f; ray[n * 7 + k] = 0.0f; ray[n * 8 + k] = 1.0f;
                word[n * 9 + k] = 0xFFFFFFFFu; word[n * 10 + k] = 0; word[n * 11 + k] = 0;
                word[n * 18 + k] = 0xFFFFFFFFu;
                if (j->work) {
                    size_t i = (size_t)(row - b0) * j->w + col;
                    for (int a = 0; a < 3; a++) dir_out[3 * i + a] = ray[n * (4 + a) + k];
                }
            }
            j->isect(valid, j->scene, ray, j->args);
            if (j->work)
                for (int k = 0; k < n; k++) {
                    if (!valid[k] || word[n * 18 + k] == 0xFFFFFFFFu) continue;
                    float u = ray[n * 15 + k], v = ray[n * 16 + k], m = 1.0f - u - v;
                    m = u < m ? u : m; m = v < m ? v : m;
                    if (m <= TIE) retrace(j->scene, ray, word, n, k);
                }
            for (int k = 0; k < n; k++) {
                int row = tr + k / tw, col = tc + k % tw;
                if (!valid[k]) continue;
                int hit = word[n * 18 + k] != 0xFFFFFFFFu;
                hits += hit;
                if (!j->work) continue;
                size_t i = (size_t)(row - b0) * j->w + col;
                t_out[i] = hit ? ray[n * 8 + k] : INFINITY;
                geom_out[i] = hit ? (int32_t)word[n * 18 + k] : -1;
                prim_out[i] = hit ? (int32_t)word[n * 17 + k] : -1;
                for (int a = 0; a < 3; a++) ng_out[3 * i + a] = hit ? ray[n * (12 + a) + k] : 0.0f;
            }
        }
      if (j->work) {  /* the band's t and ids into the frame's arrays, as the harness does */
          size_t first = (size_t)b0 * j->w, m = (size_t)(b1 - b0) * j->w;
          for (size_t i = 0; i < m; i++) {
              j->frame_t[first + i] = t_out[i];
              j->frame_geom[first + i] = geom_out[i];
              j->frame_prim[first + i] = prim_out[i];
          }
      }
    }
    free(t_out); free(ng_out); free(dir_out); free(geom_out); free(prim_out);
    j->hits = hits;
    return NULL;
}

static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }

int main(int argc, char **argv) {
    if (argc != 8 && argc != 9) {
        fprintf(stderr, "usage: packets SCENE.bin W H THREADS REPEATS LANES WORK [HITS.bin]\n");
        return 2;
    }
    FILE *f = fopen(argv[1], "rb");
    int w = atoi(argv[2]), h = atoi(argv[3]), threads = atoi(argv[4]), repeats = atoi(argv[5]), meshes;
    int lanes = atoi(argv[6]), work = atoi(argv[7]);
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
        /* the frame's arrays, allocated per frame as the harness allocates them */
        double *frame_t = work ? malloc(8 * (size_t)w * h) : NULL;
        int32_t *frame_geom = work ? malloc(4 * (size_t)w * h) : NULL, *frame_prim = work ? malloc(4 * (size_t)w * h) : NULL;
        int band_rows = BAND_RAYS / w > 0 ? BAND_RAYS / w : 1, bands = (h + band_rows - 1) / band_rows;
        int per = (bands + threads - 1) / threads * band_rows;  /* whole bands per thread, tiled from each band's top */
        for (int i = 0; i < threads; i++) {
            int r0 = i * per, r1 = (i + 1) * per < h ? (i + 1) * per : h;
            jobs[i] = (Job){scene, &args, b, xs, ys, w, r0 < h ? r0 : h, r1, lanes, work, isect,
                            frame_t, frame_geom, frame_prim, 0};
            pthread_create(&tid[i], NULL, run, &jobs[i]);
        }
        hits = 0;
        for (int i = 0; i < threads; i++) { pthread_join(tid[i], NULL); hits += jobs[i].hits; }
        double t = now() - t0;
        if (work && argc == 9 && r == repeats - 1) {
            FILE *out = fopen(argv[8], "wb");
            size_t n = (size_t)w * h;
            if (!out || fwrite(frame_t, 8, n, out) != n || fwrite(frame_geom, 4, n, out) != n
                || fwrite(frame_prim, 4, n, out) != n || fclose(out)) return 1;
        }
        free(frame_t); free(frame_geom); free(frame_prim);
        if (t < best) best = t;
    }
    printf("%.9f %ld\n", best, hits);
    return 0;
}
