// projrender explorer: scrub the sweep, switch any set of overlays off (exact patches and fixes), read the numbers.
"use strict";
(function () {
  const D = window.PROJRENDER_EXPLORER;
  const N = D.frames.length;
  const PRELOAD_AHEAD = 8;      // frames decoded ahead of the one shown (and behind, half as many)
  const RAY_PICK_PX = 6;        // a pointer within this many frame pixels of a sampled pixel picks its ray
  const FIT_KEY = "f";           // fit to window on / off (a projector: the frame as large as the window holds)
  const state = { frame: 0, hidden: new Set(), chrome: true, playing: false, view: "all", fit: false };
  const $ = (id) => document.getElementById(id);
  const stack = $("stack"), viewport = $("viewport");
  const cache = new Map();      // url -> decoded Image

  function image(url) {
    let img = cache.get(url);
    if (!img) {
      img = new Image();
      img.src = url;
      img.alt = "";
      if (img.decode) img.decode().catch(() => {});
      cache.set(url, img);
    }
    return img;
  }

  function parseHash(hash) {
    const s = { frame: 0, hidden: new Set(), chrome: true, view: "all", fit: false };
    for (const part of hash.replace(/^#/, "").split("&")) {
      const [k, v = ""] = part.split("=");
      if (k === "frame") { const n = parseInt(v, 10); if (!isNaN(n)) s.frame = Math.min(Math.max(n, 0), N - 1); }
      else if (k === "hide") v.split(",").filter((x) => D.layers.includes(x)).forEach((x) => s.hidden.add(x));
      else if (k === "chrome") s.chrome = v !== "0";
      else if (k === "fit") s.fit = v !== "0";
      else if (k === "view" && (v === "all" || v in D.panels)) s.view = v;
    }
    return s;
  }

  function formatHash(s) {
    let h = "#frame=" + s.frame;
    const hidden = D.layers.filter((x) => s.hidden.has(x));
    if (hidden.length) h += "&hide=" + hidden.join(",");
    if (s.view !== "all") h += "&view=" + s.view;
    if (!s.chrome) h += "&chrome=0";
    if (s.fit) h += "&fit=1";
    return h;
  }

  function fmt(x) { return x === null || x === undefined ? "—" : (Math.abs(x) < 1e-12 ? "0" : x.toPrecision(6)); }

  function showMatrix(f) {
    const pre = $("matrix");
    pre.textContent = "";
    f.matrix.forEach((row, r) => {
      row.forEach((x, c) => {
        const span = document.createElement("span");
        span.textContent = fmt(x).padStart(13);
        if (f.changed[r][c]) span.className = "hi";
        pre.appendChild(span);
      });
      pre.appendChild(document.createTextNode("\n"));
    });
  }

  function draw() {
    const f = D.frames[state.frame];
    const nodes = [image(f.file)];
    for (const name of [...D.layers].reverse()) {  // the first layers on top: rays over markers (see docs)
      const p = f.patches[name];
      if (!p || !state.hidden.has(name)) continue;  // a patch shows the frame without its layer
      const img = image(p[0]);
      img.style.left = p[1] + "px"; img.style.top = p[2] + "px";
      img.dataset.layer = name;
      nodes.push(img);
    }
    nodes[0].style.left = "0px"; nodes[0].style.top = "0px";
    stack.replaceChildren(...nodes, fixCanvas);
    drawFixes(f);
    document.body.classList.toggle("fit", state.fit);
    layout();
    $("slider").value = state.frame;
    $("where").textContent = `frame ${f.index} of ${N - 1}: O = ${f.O.toFixed(4)}, u = ${f.u.toFixed(4)}`;
    $("slider").setAttribute("aria-valuetext", $("where").textContent);
    showMatrix(f);
    for (const box of document.querySelectorAll("#layers input")) box.checked = !state.hidden.has(box.value);
    $("view").value = state.view;
    $("play").textContent = state.playing ? "Pause" : "Play";
    $("play").setAttribute("aria-label", state.playing ? "Pause" : "Play");
    document.body.classList.toggle("bare", !state.chrome);
    document.body.dataset.frame = state.frame;
    document.body.dataset.hidden = D.layers.filter((x) => state.hidden.has(x)).join(",");
    document.body.dataset.view = state.view;
    if (location.hash !== formatHash(state)) history.replaceState(null, "", formatHash(state));
    preload();
  }

  // Where two or more hidden layers touch a tile, the patches alone are not the render: the tile's
  // exact pixels for that hidden set are drawn from the frame's atlas (docs/explorer.md, "Layers").
  const fixCanvas = document.createElement("canvas");
  fixCanvas.id = "fixes";
  function hiddenMask() { let m = 0; D.layers.forEach((x, i) => { if (state.hidden.has(x)) m |= 1 << i; }); return m; }
  function popcount(m) { let c = 0; for (; m; m &= m - 1) c++; return c; }
  function drawFixes(f) {
    const mask = hiddenMask();
    fixCanvas.width = D.width; fixCanvas.height = D.height;  // cleared
    fixCanvas.dataset.cells = "0";
    if (!f.fixes || popcount(mask) < 2) return;
    const atlas = image(f.fixes.atlas);
    const paint = () => {
      if (D.frames[state.frame] !== f || hiddenMask() !== mask) return;  // the state moved on
      const ctx = fixCanvas.getContext("2d");
      ctx.imageSmoothingEnabled = false;
      let cells = 0;
      for (const t of f.fixes.tiles) {  // [x, y, w, h, touching layers, hidden set, cell, hidden set, cell, ...]
        const hidden = mask & t[4];
        if (popcount(hidden) < 2) continue;
        for (let j = 5; j < t.length; j += 2) {
          if (t[j] !== hidden) continue;
          const sx = (t[j + 1] % D.atlas_columns) * D.tile, sy = Math.floor(t[j + 1] / D.atlas_columns) * D.tile;
          ctx.drawImage(atlas, sx, sy, t[2], t[3], t[0], t[1], t[2], t[3]);
          cells++;
          break;
        }
      }
      fixCanvas.dataset.cells = String(cells);
    };
    if (atlas.complete && atlas.naturalWidth) paint(); else atlas.addEventListener("load", paint, { once: true });
  }

  function shownCell() { return state.view === "all" ? [0, 0, D.width, D.height] : D.panels[state.view]; }

  // The frame (or the panel shown) at 1:1, or in fit mode scaled to the window keeping its aspect.
  let scale = 1;
  function layout() {
    const cell = shownCell();
    scale = state.fit ? Math.min(window.innerWidth / cell[2], window.innerHeight / cell[3]) : 1;
    if (!(scale > 0)) scale = 1;
    viewport.style.width = cell[2] * scale + "px"; viewport.style.height = cell[3] * scale + "px";
    stack.style.left = -cell[0] * scale + "px"; stack.style.top = -cell[1] * scale + "px";
    stack.style.transform = scale === 1 ? "" : `scale(${scale})`;
    document.body.dataset.scale = scale;
  }

  function setFit(on) {
    state.fit = on;
    draw();
  }

  function preload() {
    for (let d = -PRELOAD_AHEAD / 2; d <= PRELOAD_AHEAD; d++) {
      const k = state.frame + d;
      if (k < 0 || k >= N) continue;
      const f = D.frames[k];
      image(f.file);
      for (const name of state.hidden) if (f.patches[name]) image(f.patches[name][0]);
      if (f.fixes && state.hidden.size > 1) image(f.fixes.atlas);
    }
  }

  function go(k) {
    state.frame = Math.min(Math.max(k, 0), N - 1);
    draw();
  }

  let timer = null, last = 0;
  function tick(t) {
    const speed = parseFloat($("speed").value);
    if (!last) last = t;
    if (t - last >= 1000 / (D.fps * speed)) {
      last = t;
      if (state.frame === N - 1) {
        if ($("loop").checked) go(0); else { setPlaying(false); return; }
      } else go(state.frame + 1);
    }
    timer = requestAnimationFrame(tick);
  }
  function setPlaying(on) {
    state.playing = on;
    if (timer) cancelAnimationFrame(timer);
    timer = null; last = 0;
    if (on) timer = requestAnimationFrame(tick);
    draw();
  }

  function key(e) {
    if (e.target.tagName === "SELECT" || (e.target.tagName === "INPUT" && e.target.type !== "range"
        && e.target.type !== "checkbox")) return;
    if (e.key === " " && (e.target.tagName === "BUTTON" || e.target.type === "checkbox")) return;  // its own action
    const moves = { ArrowRight: 1, ArrowLeft: -1 };
    if (e.key in moves) go(state.frame + moves[e.key]);
    else if (e.key === "Home") go(0);
    else if (e.key === "End") go(N - 1);
    else if (e.key === " ") setPlaying(!state.playing);
    else if (e.key.toLowerCase() === FIT_KEY && !e.ctrlKey && !e.metaKey && !e.altKey) setFit(!state.fit);
    else return;
    e.preventDefault();
  }

  function pick(e) {
    const f = D.frames[state.frame], prim = D.panels.primary;
    if (!prim || !f.rays.length) return null;
    const box = viewport.getBoundingClientRect();
    const cell = shownCell();  // pointer to frame pixels: undo the fit mode's scale
    const x = (e.clientX - box.left) / scale + cell[0] - prim[0], y = (e.clientY - box.top) / scale + cell[1] - prim[1];
    let best = null, bestD = RAY_PICK_PX;
    for (const r of f.rays) {
      const d = Math.hypot(r.pixel[0] - x, r.pixel[1] - y);
      if (d <= bestD) { best = r; bestD = d; }
    }
    return best;
  }
  let pinned = false;
  function showRay(r) {
    $("ray").textContent = r === null ? "—" : Object.entries(r).map(([k, v]) =>
      k.padEnd(9) + (Array.isArray(v) ? "(" + v.map(fmt).join(", ") + ")" : typeof v === "number" ? fmt(v) : (v ?? "—"))
    ).join("\n");
  }

  function build() {
    $("slider").max = N - 1;
    $("slider").addEventListener("input", () => go(parseInt($("slider").value, 10)));
    $("play").addEventListener("click", () => setPlaying(!state.playing));
    const fs = $("layers");
    for (const name of D.layers) {
      const id = "layer-" + name;
      const box = document.createElement("input");
      box.type = "checkbox"; box.id = id; box.value = name; box.checked = true;
      box.addEventListener("change", () => { box.checked ? state.hidden.delete(name) : state.hidden.add(name); draw(); });
      const label = document.createElement("label");
      label.htmlFor = id; label.textContent = name.replace("_", " ");
      fs.append(box, label);
    }
    if (!D.layers.length) fs.hidden = true;
    const view = $("view");
    for (const v of ["all", ...Object.keys(D.panels)]) view.add(new Option(v === "all" ? "all panels" : v, v));
    view.disabled = Object.keys(D.panels).length < 2;
    view.addEventListener("change", () => { state.view = view.value; draw(); });
    document.addEventListener("keydown", key);
    viewport.addEventListener("mousemove", (e) => { if (!pinned) showRay(pick(e)); });
    viewport.addEventListener("click", (e) => { const r = pick(e); pinned = r !== null; showRay(r); });
    window.addEventListener("hashchange", () => { Object.assign(state, parseHash(location.hash)); draw(); });
    window.addEventListener("resize", () => { if (state.fit) layout(); });
  }

  // ?selftest: drive the controls as a user would and report what the page did (for the tests).
  function selftest() {
    const out = [];
    const press = (k) => { document.dispatchEvent(new KeyboardEvent("keydown", { key: k, bubbles: true }));
      out.push([k, state.frame, location.hash]); };
    press("Home"); press("ArrowRight"); press("ArrowRight"); press("ArrowLeft"); press("End"); press("ArrowRight");
    press("Home"); press("ArrowLeft");
    const slider = $("slider");
    slider.value = String(N - 1); slider.dispatchEvent(new Event("input"));
    out.push(["slider", state.frame, location.hash]);
    const box = document.querySelector("#layers input");
    if (box) { box.checked = false; box.dispatchEvent(new Event("change")); out.push(["toggle " + box.value, state.frame, location.hash]); }
    press(" "); out.push(["playing", state.playing]); press(" "); out.push(["playing", state.playing]);
    state.view = "all"; draw();
    const ray = D.frames[state.frame].rays.find((r) => r.hit !== null), prim = D.panels.primary;
    if (ray && prim) {
      const box = viewport.getBoundingClientRect();
      const at = { clientX: box.left + prim[0] + ray.pixel[0], clientY: box.top + prim[1] + ray.pixel[1], bubbles: true };
      viewport.dispatchEvent(new MouseEvent("mousemove", at));
      out.push(["hover", ray.pixel, $("ray").textContent]);
      viewport.dispatchEvent(new MouseEvent("click", at));
      viewport.dispatchEvent(new MouseEvent("mousemove", { clientX: box.left + 1, clientY: box.top + 1, bubbles: true }));
      out.push(["pinned", $("ray").textContent]);
    }
    const pre = document.createElement("pre"); pre.id = "selftest"; pre.textContent = JSON.stringify(out);
    document.body.appendChild(pre);
  }

  window.projrenderExplorer = { state, parseHash, formatHash, go, key, draw, layout };
  build();
  Object.assign(state, parseHash(location.hash));
  draw();
  const first = image(D.frames[state.frame].file);  // when the first frame is decoded (ms since navigation)
  (first.decode ? first.decode() : Promise.resolve()).then(() => {
    document.body.dataset.firstFrameMs = Math.round(performance.now());
  }).catch(() => {});
  if (new URLSearchParams(location.search).has("selftest")) selftest();
})();
