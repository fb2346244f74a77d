// projrender serve: the page. It holds a state ({u: swept key -> sweep parameter, set: key -> value}),
// sends it on every change and draws the pictures the server sends back (raw sRGB bytes: exact).
"use strict";
(function () {
  const params = new URLSearchParams(location.search);
  const token = params.get("token") || "";
  const canvas = document.getElementById("frame");
  const ctx = canvas.getContext("2d", { alpha: false });
  const $ = (id) => document.getElementById(id);
  const ORBIT_RAD_PER_PX = 0.01, DOLLY_PER_WHEEL = 0.0015, MIN_POLAR = 0.05;
  const RAY_PICK_PX = 6;  // a pointer within this many pixels of a sampled pixel picks its ray (as the explorer)

  const live = {
    config: null, state: { u: {}, set: {} }, sent: 0, shownId: -1, exact: null, picture: null,
    errors: [], pictures: 0, exactPictures: 0, keyframes: [], saved: [],
    log: [],  // the last LOG_LENGTH events: {t (ms, performance.now), what: "draft" | "exact" | "down" | "up", id}
  };
  const LOG_LENGTH = 4000;
  function note(what, id) {
    live.log.push({ t: performance.now(), what, id });
    if (live.log.length > LOG_LENGTH) live.log.splice(0, live.log.length - LOG_LENGTH);
  }
  window.projrenderLive = live;  // what a test (or a curious user) reads

  let ws = null, pointer = null, hover = null;

  function connect() {
    const scheme = location.protocol === "https:" ? "wss" : "ws";
    ws = new WebSocket(`${scheme}://${location.host}/ws?token=${encodeURIComponent(token)}`);
    ws.binaryType = "arraybuffer";
    ws.onopen = () => status("connected");
    ws.onclose = () => status("disconnected (reload the page when the server runs)");
    ws.onmessage = (event) => (typeof event.data === "string" ? onText(JSON.parse(event.data)) : onPicture(event.data));
  }

  function status(text) { $("status").textContent = text; }

  // the config's errors (until it loads again) over the last state's (until a picture comes)
  let configErrors = [], stateErrors = [];
  function showErrors() {
    live.errors = [...configErrors, ...stateErrors];
    $("errors").hidden = !live.errors.length;
    $("errors").textContent = live.errors.join("\n");
  }

  function onText(message) {
    if (message.type === "config") {
      const first = live.config === null;
      live.config = message;
      configErrors = [];
      showErrors();
      build(message, first);
    } else if (message.type === "config_error") {
      configErrors = message.lines;
      showErrors();
      status("the config has errors: showing the last good one");
    } else if (message.type === "saved") {
      live.saved.push(message);
      $("saved").textContent = live.saved.map((m) => m.kind === "sweep"
        ? `sweep: ${m.path} (${m.frames} frames, keyframes at ${m.keyframe_frames.join(", ")})`
        : `figure: ${m.files.join(", ")}`).join("\n");
    } else if (message.type === "error") {
      stateErrors = message.lines;
      showErrors();
      status("error");
    }
  }

  function onPicture(buffer) {
    const view = new DataView(buffer);
    const length = view.getUint32(0);
    const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 4, length)));
    if (header.id < live.shownId) return;  // an older state than the one shown
    live.shownId = header.id;
    const rgb = new Uint8Array(buffer, 4 + length);
    const image = new ImageData(header.width, header.height);
    const rgba = image.data;
    for (let i = 0, j = 0; i < rgb.length; i += 3, j += 4) {
      rgba[j] = rgb[i]; rgba[j + 1] = rgb[i + 1]; rgba[j + 2] = rgb[i + 2]; rgba[j + 3] = 255;
    }
    live.pictures += 1;
    live.picture = header;
    if (header.draft) {
      const scratch = document.createElement("canvas");
      scratch.width = header.width; scratch.height = header.height;
      scratch.getContext("2d").putImageData(image, 0, 0);
      ctx.imageSmoothingEnabled = true;
      ctx.drawImage(scratch, 0, 0, canvas.width, canvas.height);
      status("draft");
    } else {
      if (canvas.width !== header.width || canvas.height !== header.height) {
        canvas.width = header.width; canvas.height = header.height;
      }
      ctx.putImageData(image, 0, 0);
      live.exact = header;
      live.exactPictures += 1;
      $("yaml").textContent = header.overrides || "";
      stateErrors = [];
      showErrors();
      status("exact");
    }
    note(header.draft ? "draft" : "exact", header.id);  // drawn
    $("pose").textContent = Object.entries(header.cameras).map(([name, c]) =>
      `${name}: eye [${c.eye.map((x) => x.toFixed(3)).join(", ")}], target [${c.target.map((x) => x.toFixed(3))
        .join(", ")}], O ${c.O.toFixed(3)}`).join("\n");
  }

  function send(draft) {
    if (!ws || ws.readyState !== WebSocket.OPEN) return;
    live.sent += 1;
    ws.send(JSON.stringify({ type: "render", id: live.sent, state: live.state, draft: !!draft }));
  }
  live.send = send;  // the state changed from outside the controls (a script, a test): ask for its picture

  // ------------------------------------------------------------- controls

  function build(config, first) {
    $("config").textContent = config.config;
    const sliders = $("sliders");
    sliders.querySelectorAll(".slider").forEach((el) => el.remove());
    const start = first ? Math.min(Math.max(parseInt(params.get("frame") || "0", 10) || 0, 0), config.frames - 1) : null;
    const number = $("frame-number");
    number.max = String(config.frames - 1);
    if (first) number.value = String(start);
    const swept = new Set(config.swept.map((s) => s.key));
    for (const key of Object.keys(live.state.u)) if (!swept.has(key)) delete live.state.u[key];
    for (const s of config.swept) {
      if (first || !(s.key in live.state.u)) live.state.u[s.key] = s.at[start === null ? 0 : start];
      sliders.appendChild(slider(s.key, `${s.key} (sweep parameter)`, live.state.u[s.key],
        (v) => { live.state.u[s.key] = v; }));
    }
    if (!swept.has("cameras.primary.O")) {
      const key = "cameras.primary.O";
      const value = key in live.state.set ? live.state.set[key] : null;
      sliders.appendChild(slider(key, "O (primary)", value === null ? 0 : value, (v) => { live.state.set[key] = v; },
        value === null));
    }
    const layers = $("layers");
    layers.textContent = "";
    for (const [name, key] of Object.entries(config.layers)) {
      const box = document.createElement("input");
      box.type = "checkbox"; box.id = `layer-${name}`; box.dataset.layer = name;
      box.checked = key in live.state.set ? !!live.state.set[key] : config.drawn.includes(name);
      box.addEventListener("change", () => { live.state.set[key] = box.checked; send(false); });
      const label = document.createElement("label");
      label.appendChild(box); label.append(` ${name.replace("_", " ")}`);
      layers.appendChild(label);
    }
    fill($("theme"), config.themes, "theme");
    fill($("layout"), config.layouts, "layout");
    send(false);
  }

  function slider(key, text, value, set, untouched) {
    const label = document.createElement("label");
    label.className = "slider";
    const input = document.createElement("input");
    input.type = "range"; input.min = "0"; input.max = "1"; input.step = "0.001"; input.value = String(value);
    input.dataset.key = key;
    const shown = document.createElement("span");
    shown.textContent = untouched ? " (as configured)" : ` ${Number(value).toFixed(3)}`;
    input.addEventListener("pointerdown", () => note("down", live.sent));
    input.addEventListener("pointerup", () => note("up", live.sent));
    input.addEventListener("input", () => { set(Number(input.value)); shown.textContent = ` ${Number(input.value).toFixed(3)}`; send(true); });
    label.append(text, shown, input);
    return label;
  }

  function fill(select, names, key) {
    select.textContent = "";
    for (const name of ["(as configured)", ...names]) {
      const option = document.createElement("option");
      option.value = name.startsWith("(") ? "" : name; option.textContent = name;
      select.appendChild(option);
    }
    select.value = live.state.set[key] || "";
    select.onchange = () => {
      if (select.value) live.state.set[key] = select.value; else delete live.state.set[key];
      send(false);
    };
  }

  $("frame-number").addEventListener("change", () => {
    const k = Math.min(Math.max(parseInt($("frame-number").value, 10) || 0, 0), live.config.frames - 1);
    for (const s of live.config.swept) live.state.u[s.key] = s.at[k];
    $("sliders").querySelectorAll("input[type=range]").forEach((input) => {
      if (input.dataset.key in live.state.u) input.value = String(live.state.u[input.dataset.key]);
    });
    send(false);
  });

  // ------------------------------------------------------------- to batch

  $("add-keyframe").addEventListener("click", () => {
    live.keyframes.push(JSON.parse(JSON.stringify(live.state)));
    $("keyframes").textContent = `${live.keyframes.length} keyframe${live.keyframes.length > 1 ? "s" : ""}`;
    $("save-sweep").disabled = false;
  });
  // saves are numbered -1, -2, ...: apart from the renders, whose ids count the pictures asked for
  let saves = 0;
  $("save-sweep").addEventListener("click", () => {
    ws.send(JSON.stringify({ type: "save_sweep", id: -(++saves), keyframes: live.keyframes }));
  });
  $("save-figure").addEventListener("click", () => {
    ws.send(JSON.stringify({ type: "save_figure", id: -(++saves), state: live.state }));
  });

  $("reset").addEventListener("click", () => { resetCameras(null); send(false); });

  function resetCameras(name) {
    for (const key of Object.keys(live.state.set)) {
      const m = key.match(/^cameras\.([^.]+)\.(eye|target|up)$/);
      if (m && (name === null || m[1] === name)) delete live.state.set[key];
    }
  }

  // ------------------------------------------------------------- orbit and dolly

  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const unit = (a) => scale(a, 1 / Math.hypot(a[0], a[1], a[2]));

  function rotate(v, axis, angle) {  // Rodrigues: v turned by angle about the unit axis
    const c = Math.cos(angle), s = Math.sin(angle);
    return add(add(scale(v, c), scale(cross(axis, v), s)), scale(axis, dot(axis, v) * (1 - c)));
  }

  // The eye orbited about the target: azimuth about up, then elevation about the
  // camera's right axis, kept MIN_POLAR (radians) away from up and down.
  function orbit(pose, dx, dy) {
    const up = unit(pose.up);
    let v = rotate(sub(pose.eye, pose.target), up, -dx * ORBIT_RAD_PER_PX);
    const polar = Math.acos(Math.max(-1, Math.min(1, dot(unit(v), up))));
    const turn = Math.max(MIN_POLAR - polar, Math.min(Math.PI - MIN_POLAR - polar, -dy * ORBIT_RAD_PER_PX));
    v = rotate(v, unit(cross(up, v)), turn);
    return add(pose.target, v);
  }

  // the pointer in the exact picture's pixels
  function framePoint(event) {
    const rect = canvas.getBoundingClientRect();
    return [(event.clientX - rect.left) * canvas.width / rect.width, (event.clientY - rect.top) * canvas.height / rect.height];
  }

  function panelAt(event) {
    const picture = live.exact || live.picture;
    if (!picture) return null;
    const [x, y] = framePoint(event);
    return picture.panels.find((p) => x >= p.x && x < p.x + p.w && y >= p.y && y < p.y + p.h) || null;
  }

  function cameraFor(event, panel) {
    if (event.shiftKey) return "primary";
    if (!panel || panel.name === "primary" || !live.picture.cameras[panel.name]) return null;
    if (live.config.framed.includes(panel.name)) return null;  // it places itself (framing)
    return panel.name;
  }

  canvas.addEventListener("pointerdown", (event) => {
    const panel = panelAt(event), name = cameraFor(event, panel);
    if (!name) return;
    canvas.setPointerCapture(event.pointerId);
    note("down", live.sent);
    pointer = { name, x: event.clientX, y: event.clientY, pose: live.picture.cameras[name] };
  });
  // the sampled ray nearest the pointer in the primary panel, as the explorer reports it
  function pickRay(event) {
    const picture = live.exact;
    const primary = picture && picture.panels.find((p) => p.name === "primary");
    if (!primary || !picture.rays) return null;
    const [fx, fy] = framePoint(event);
    const x = fx - primary.x, y = fy - primary.y;
    let best = null, bestD = RAY_PICK_PX;
    for (const r of picture.rays) {
      const d = Math.hypot(r.pixel[0] - x, r.pixel[1] - y);
      if (d <= bestD) { best = r; bestD = d; }
    }
    return best;
  }
  const fmt = (v) => (Math.abs(v) >= 1e4 || (v !== 0 && Math.abs(v) < 1e-3) ? v.toExponential(3) : v.toFixed(4));
  function showRay(r) {
    live.ray = r;
    $("ray").textContent = r === null ? "—" : Object.entries(r).map(([k, v]) => k.padEnd(9) +
      (Array.isArray(v) ? `(${v.map(fmt).join(", ")})` : typeof v === "number" ? fmt(v) : (v ?? "—"))).join("\n");
  }

  canvas.addEventListener("pointermove", (event) => {
    hover = panelAt(event);
    if (!pointer) showRay(pickRay(event));
    if (!pointer) return;
    const eye = orbit(pointer.pose, event.clientX - pointer.x, event.clientY - pointer.y);
    live.state.set[`cameras.${pointer.name}.eye`] = eye;
    live.state.set[`cameras.${pointer.name}.target`] = pointer.pose.target;
    send(true);
  });
  const release = () => { if (pointer) note("up", live.sent); pointer = null; };
  canvas.addEventListener("pointerup", release);
  canvas.addEventListener("pointercancel", release);
  canvas.addEventListener("wheel", (event) => {
    const panel = panelAt(event), name = cameraFor(event, panel);
    if (!name) return;
    event.preventDefault();
    const pose = live.picture.cameras[name];
    const v = scale(sub(pose.eye, pose.target), Math.exp(event.deltaY * DOLLY_PER_WHEEL));
    live.state.set[`cameras.${name}.eye`] = add(pose.target, v);
    live.state.set[`cameras.${name}.target`] = pose.target;
    live.picture.cameras[name] = { ...pose, eye: add(pose.target, v) };  // the next wheel step starts here
    send(true);
  }, { passive: false });
  canvas.addEventListener("keydown", (event) => {
    if (event.key !== "r" && event.key !== "R") return;
    const name = hover && live.picture && live.picture.cameras[hover.name] ? hover.name : null;
    resetCameras(name);
    send(false);
  });

  connect();
})();
