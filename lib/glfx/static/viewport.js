// glfx viewport: draws a figure's frames on a canvas and keeps the frames of the states one step away.
//
// One player serves two hosts: the live figure (an anywidget fed by the kernel, `export default`) and the decks'
// flipbook (`createPlayer`, fed from frames embedded in the page). A frame's key is the state it shows. In the live
// figure that is the camera's generation, then every control's position on its grid ("2|12,0,1,#a0b0c0", as
// glfx.viewport.state_key writes it): after every input the player computes the key of the state its widgets show
// and paints the cached frame of that key, if it holds one, with no kernel message.

const DECODE = { premultiplyAlpha: "none", colorSpaceConversion: "none" };
const MIME = { png: "image/png", jpeg: "image/jpeg", cache: "image/jpeg" };

// a frame's bytes decoded into something drawImage takes (and close() releases). JPEG through WebCodecs'
// ImageDecoder where the browser has it (measured the quickest: about half of createImageBitmap's time in Chromium,
// browser/frame_costs.py); the exact PNG at rest through createImageBitmap, untouched by colour management
function decode(bytes, format) {
  const type = MIME[format] || "image/jpeg";
  if (type === "image/jpeg" && typeof ImageDecoder === "function") {
    const dec = new ImageDecoder({ data: bytes, type });
    return dec.decode().then(({ image }) => { dec.close(); return image; });
  }
  return createImageBitmap(new Blob([bytes], { type }), DECODE);
}

// near(key): the keys worth keeping decoded while `key` is on show (a bounded window)
export function createPlayer(el, { width, height, near = () => [], settle = 80 }) {
  el.classList.add("glfx-viewport");
  const canvas = document.createElement("canvas");
  canvas.width = width;
  canvas.height = height;
  canvas.style.width = `${width}px`;
  canvas.style.height = `${height}px`;
  canvas.style.display = "block";
  el.appendChild(canvas);
  const ctx = canvas.getContext("2d", { alpha: false });
  const state = { current: null, shown: null, pending: null, painted: 0, cache: new Map(), bitmaps: new Map(),
                  bytes: 0, seq: 0, drawn: 0, last: null, offered: null };
  let want = null, decoding = false, windowTimer = null, windowBusy = false;

  function mark(key, format) {
    state.painted += 1;
    state.shown = key;
    canvas.dataset.painted = String(state.painted);
    canvas.dataset.key = key === null ? "" : key;
    canvas.dataset.format = format;
  }

  function draw(bitmap, key, format, seq) {
    ctx.drawImage(bitmap, 0, 0, width, height);
    state.drawn = seq;
    mark(key, format);
  }

  // paint a frame's bytes: one decode at a time, the latest wish next (a drag's intermediate wishes are skipped,
  // never queued); a decoded frame is drawn unless a later one was drawn meanwhile. state.last times the last one.
  async function paintBytes(bytes, key, format) {
    state.pending = key;                       // what the canvas will show once this decodes
    want = { bytes, key, format, seq: ++state.seq };
    if (decoding) return;
    decoding = true;
    try {
      while (want !== null) {
        const job = want, t0 = performance.now();
        want = null;
        const bitmap = await decode(job.bytes, job.format);
        const t1 = performance.now();
        if (job.seq > state.drawn) {
          draw(bitmap, job.key, job.format, job.seq);
          if (state.pending === job.key && want === null) state.pending = null;
          state.last = { format: job.format, bytes: job.bytes.byteLength, decodeMs: t1 - t0,
                         drawMs: performance.now() - t1 };
        }
        bitmap.close();
      }
    } finally {
      decoding = false;
    }
  }

  // keep decoded ImageBitmaps for the current key and the keys near it, so a step to one of them paints at once.
  // Decoded once the input rests (`settle` ms), one at a time, nearest first: a drag decodes only what it paints.
  function refreshWindow() {
    clearTimeout(windowTimer);
    windowTimer = setTimeout(decodeWindow, settle);
  }

  async function decodeWindow() {
    if (windowBusy) { refreshWindow(); return; }
    const wanted = state.current === null ? [] : [state.current, ...near(state.current)];
    const keep = new Set(wanted);
    for (const [k, b] of state.bitmaps) {
      if (!keep.has(k)) { b.close(); state.bitmaps.delete(k); }
    }
    windowBusy = true;
    try {
      for (const k of wanted) {
        const bytes = state.cache.get(k);
        if (!bytes || state.bitmaps.has(k)) continue;
        const b = await createImageBitmap(new Blob([bytes], { type: "image/jpeg" }), DECODE);
        if (state.cache.get(k) !== bytes || !new Set([state.current, ...near(state.current)]).has(k)) {
          b.close();
          break;                                       // the state moved on: the next rest decodes its window
        }
        state.bitmaps.set(k, b);
      }
    } finally {
      windowBusy = false;
    }
  }

  // the state the widgets show now (what the canvas should show), without painting
  function follow(key) {
    state.current = key;
    canvas.dataset.current = key === null ? "" : key;
  }

  // the widgets now show the state `key` (null: a state no frame can have): paint its cached frame, if any;
  // true when painted or painting
  function show(key) {
    follow(key);
    state.pending = null;
    const bitmap = key === null ? null : state.bitmaps.get(key);
    let hit = false;
    if (bitmap) {
      want = null;                             // a decode in flight for an earlier state is not drawn over this
      draw(bitmap, key, "cache", ++state.seq);
      hit = true;
    } else if (key !== null && state.cache.has(key)) {
      paintBytes(state.cache.get(key), key, "cache");
      hit = true;
    }
    refreshWindow();
    return hit;
  }

  // cached frames: one JPEG (an ArrayBuffer) per key
  function addFrames(keys, frames) {
    keys.forEach((k, i) => {
      const old = state.cache.get(k);
      if (old) state.bytes -= old.byteLength;
      state.cache.set(k, frames[i]);
      state.bytes += frames[i].byteLength;
    });
    // the canvas already shows (or is decoding) a frame of this state: the kernel's exact one is not replaced
    const here = state.current !== null && (state.pending === state.current
                                            || (state.pending === null && state.shown === state.current));
    if (!here && keys.includes(state.current)) show(state.current);
    else refreshWindow();
  }

  // the kernel planned again: drop every cached frame but these
  function keep(keys) {
    const kept = new Set(keys);
    for (const [k, bytes] of state.cache) {
      if (!kept.has(k)) { state.cache.delete(k); state.bytes -= bytes.byteLength; }
    }
    refreshWindow();
  }

  // a frame from the kernel (its bytes, "png" or "jpeg") for state `key`: painted unless it is a late frame of
  // another state and the canvas can show the current state from the cache
  function offer(bytes, key, format) {
    state.offered = performance.now();
    if (key !== state.current && state.current !== null && state.cache.has(state.current)) return false;
    paintBytes(bytes, key, format);
    return true;
  }

  const player = { canvas, state, show, follow, addFrames, keep, offer, refresh: refreshWindow };
  canvas.glfxPlayer = player;                  // for the browser tests and the benchmark
  return player;
}

// the key of the state the widgets show, as glfx.viewport.state_key writes it (null: a value off its grid)
export function keyOf(grids, models, generation) {
  const parts = [];
  for (let k = 0; k < grids.length; k++) {
    const g = grids[k], m = models[k];
    if (g.kind === "color") { parts.push(String(m.get("value")).toLowerCase()); continue; }
    let i;
    if (g.kind === "choice") i = m.get("index");
    else if (g.kind === "toggle") i = m.get("value") ? 1 : 0;
    else {
      const x = (m.get("value") - g.min) / g.step;
      i = Math.round(x);
      if (Math.abs(x - i) > 1e-6) return null;
    }
    if (typeof i !== "number" || i < 0 || i >= g.count) return null;
    parts.push(String(i));
  }
  return `${generation}|${parts.join(",")}`;
}

// keys one control away from `key`: control k moved by d steps, for d in 1..reach (within its grid)
function stepsAway(grids, key, k, reach) {
  const out = [];
  const bar = key.indexOf("|");
  const parts = key.slice(bar + 1).split(",");
  const at = Number(parts[k]);
  for (let d = 1; d <= reach; d++) {
    for (const i of [at + d, at - d]) {
      if (i < 0 || i >= grids[k].count) continue;
      const moved = parts.slice();
      moved[k] = String(i);
      out.push(`${key.slice(0, bar)}|${moved.join(",")}`);
    }
  }
  return out;
}

function bytesOf(view) {
  if (view instanceof ArrayBuffer) return view;
  return view.buffer.slice(view.byteOffset, view.byteOffset + view.byteLength);
}

// the one figure of the page whose window of decoded frames is wide (every control's neighbours): the one a student
// works with, the last whose controls or picture were touched
const pages = globalThis.__glfxViewports || (globalThis.__glfxViewports = { active: null });

async function render({ model, el, host }) {
  const grids = model.get("grids");
  const refs = model.get("models");
  const mainAt = grids.findIndex((g) => g.name === model.get("main"));
  const cap = model.get("decoded");
  let lastMoved = -1, controls = null;
  // decoded near the current state: the main control's nearest steps; for the active figure, those of the control
  // moved last, then one step of every other control, up to `decoded` frames in all
  const near = (key) => {
    const out = mainAt >= 0 && grids[mainAt].kind !== "color" ? stepsAway(grids, key, mainAt, model.get("window")) : [];
    if (pages.active !== player) return out;
    if (lastMoved >= 0 && lastMoved !== mainAt && grids[lastMoved].kind !== "color") {
      out.push(...stepsAway(grids, key, lastMoved, model.get("neighbours")));
    }
    grids.forEach((g, k) => {
      if (k !== mainAt && k !== lastMoved && g.kind !== "color") out.push(...stepsAway(grids, key, k, 1));
    });
    return out.slice(0, cap);
  };
  const player = createPlayer(el, { width: model.get("width"), height: model.get("height"), near });
  const activate = () => {
    if (pages.active === player) return;
    const before = pages.active;
    pages.active = player;
    if (before) before.refresh();          // back to its narrow window
    player.refresh();
  };
  const current = () => (controls === null ? null : keyOf(grids, controls, model.get("generation")));
  const fromModel = () => {
    const data = model.get("frame");
    if (!data || !data.byteLength) return;
    const format = model.get("frame_format");
    if (controls !== null) player.follow(current());   // the generation may have changed with this frame
    player.offer(bytesOf(data), model.get("frame_key") || null, format);
  };
  model.on("change:frame_seq", fromModel);   // every frame sent, even the same bytes again
  fromModel();
  model.on("msg:custom", (msg, buffers) => {
    if (msg.kind === "frames") {
      player.addFrames(msg.keys, buffers.map(bytesOf));
    } else if (msg.kind === "keep") {
      player.keep(msg.keys);
    }
  });
  if (model.get("orbit")) attachOrbit(model, player.canvas);
  player.canvas.addEventListener("pointerenter", activate);
  requestAnimationFrame(() => {              // the figure's whole box (controls too), once it is in the page
    const box = el.closest(".glfx-figure");
    if (box) { box.addEventListener("pointerenter", activate); box.addEventListener("focusin", activate); }
  });

  // every control's own model: a local change (a drag, a key, a click in this page) paints a cached frame at once
  controls = await Promise.all(refs.map((ref) => {
    const id = String(ref).replace(/^IPY_MODEL_/, "");
    return model.widget_manager ? model.widget_manager.get_model(id) : host.getModel(`anywidget:${id}`);
  }));
  player.follow(current());
  controls.forEach((control, k) => {
    control.on(grids[k].kind === "choice" ? "change:index" : "change:value", () => {
      lastMoved = k;
      activate();
      player.show(current());
    });
  });
  model.on("change:generation", () => player.show(current()));
  model.send({ kind: "ready" });                      // the kernel starts filling the cache once the figure rests
}

// camera drags: pointer events in the picture's pixels; moves coalesce while one message is in flight (the kernel
// answers each with a frame), so only the latest position of a burst is sent
function attachOrbit(model, canvas) {
  let down = false, inflight = false, latest = null;
  const at = (e) => {
    const r = canvas.getBoundingClientRect();
    return { x: e.clientX - r.left, y: e.clientY - r.top };
  };
  const send = (msg) => {
    inflight = true;
    model.send(msg, { iopub: { status: (m) => {
      if (m.content.execution_state === "idle") { inflight = false; flush(); }
    } } });
    setTimeout(() => { inflight = false; }, 500);        // never stuck if no status comes back
  };
  const flush = () => {
    if (inflight || latest === null) return;
    const p = latest;
    latest = null;
    send({ kind: "pointer", type: "move", ...p });
  };
  canvas.addEventListener("pointerdown", (e) => {
    down = true;
    canvas.setPointerCapture(e.pointerId);
    e.preventDefault();
    model.send({ kind: "pointer", type: "down", ...at(e) });
  });
  canvas.addEventListener("pointermove", (e) => {
    if (!down) return;
    latest = at(e);
    flush();
  });
  const end = (e) => {
    if (!down) return;
    down = false;
    latest = at(e);
    inflight = false;
    flush();
    model.send({ kind: "pointer", type: "up", ...at(e) });
  };
  canvas.addEventListener("pointerup", end);
  canvas.addEventListener("pointercancel", end);
}

export default { render };
