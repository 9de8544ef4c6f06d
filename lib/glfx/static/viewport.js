// glfx viewport: draws a figure's frames on a canvas and keeps the main control's frames in the browser.
//
// One player serves two hosts: the live figure (an anywidget fed by the kernel, `export default`) and the decks'
// flipbook (`createPlayer`, fed from frames embedded in the page). A frame has a key [generation, index]: the
// generation counts changes of anything but the main control (they make the cached frames stale), the index is the
// main control's position on its grid of slider steps.

const DECODE = { premultiplyAlpha: "none", colorSpaceConversion: "none" };

export function createPlayer(el, { width, height, window: win = 3 }) {
  el.classList.add("glfx-viewport");
  const canvas = document.createElement("canvas");
  canvas.width = width;
  canvas.height = height;
  canvas.style.width = `${width}px`;
  canvas.style.height = `${height}px`;
  canvas.style.display = "block";
  el.appendChild(canvas);
  const ctx = canvas.getContext("2d", { alpha: false });
  const state = {
    gen: 0, current: -1, shown: null, pending: null, painted: 0, cache: new Map(), bitmaps: new Map(), bytes: 0,
    seq: 0,
  };

  function mark(key, format) {
    state.painted += 1;
    state.shown = key;
    canvas.dataset.painted = String(state.painted);
    canvas.dataset.key = JSON.stringify(key);
    canvas.dataset.format = format;
  }

  function draw(bitmap, key, format) {
    ctx.drawImage(bitmap, 0, 0, width, height);
    mark(key, format);
  }

  // paint a blob unless a later paint was asked for while it decoded
  async function paintBlob(blob, key, format) {
    const seq = ++state.seq;
    state.pending = key;                       // what the canvas will show once this decodes
    const bitmap = await createImageBitmap(blob, DECODE);
    if (seq === state.seq) { draw(bitmap, key, format); state.pending = null; }
    bitmap.close();
  }

  const isCurrent = (key, gen) => !!key && key[0] === gen && key[1] === state.current;

  function reset(gen) {
    state.gen = gen;
    state.cache.clear();
    state.bytes = 0;
    for (const b of state.bitmaps.values()) if (b) b.close();   // null: still decoding
    state.bitmaps.clear();
  }

  // keep decoded ImageBitmaps for the positions around the current one, so a nearby step paints at once
  function refreshWindow() {
    const lo = state.current - win, hi = state.current + win;
    for (const [i, b] of state.bitmaps) {
      if (i < lo || i > hi) { if (b) b.close(); state.bitmaps.delete(i); }
    }
    const gen = state.gen;
    for (let i = lo; i <= hi; i++) {
      const blob = state.cache.get(i);
      if (!blob || state.bitmaps.has(i)) continue;
      state.bitmaps.set(i, null);                      // decoding
      createImageBitmap(blob, DECODE).then((b) => {
        if (gen !== state.gen || !state.bitmaps.has(i)) { b.close(); return; }
        state.bitmaps.set(i, b);
      });
    }
  }

  // the main control moved to grid position `index`: paint its cached frame, if any; true when painted or painting
  function show(index) {
    state.current = index;
    state.pending = null;
    const bitmap = state.bitmaps.get(index);
    let hit = false;
    if (bitmap) {
      state.seq++;
      draw(bitmap, [state.gen, index], "cache");
      hit = true;
    } else if (state.cache.has(index)) {
      paintBlob(state.cache.get(index), [state.gen, index], "cache");
      hit = true;
    }
    refreshWindow();
    return hit;
  }

  // frames of the main control for one generation (a newer generation drops the older frames)
  function addFrames(gen, indexes, blobs) {
    if (gen < state.gen) return;
    if (gen > state.gen) reset(gen);
    indexes.forEach((i, k) => { state.cache.set(i, blobs[k]); state.bytes += blobs[k].size; });
    // the canvas already shows (or is decoding) a frame of this position: the kernel's exact one is not replaced
    const shownHere = isCurrent(state.pending, gen) || (!state.pending && isCurrent(state.shown, gen));
    if (!shownHere && state.cache.has(state.current)) show(state.current);
    else refreshWindow();
  }

  // a frame from the kernel, for key [gen, index]: painted unless it is older than what the canvas can show
  function offer(blob, key, format) {
    const [gen, index] = key;
    if (gen < state.gen) return false;
    if (gen > state.gen) reset(gen);
    if (index !== state.current && state.cache.has(state.current)) return false;   // a late frame of another step
    paintBlob(blob, key, format);
    return true;
  }

  return { canvas, state, show, addFrames, offer, reset };
}

function indexOf(grid, model) {
  if (grid.kind === "choice") return model.get("index");
  if (grid.kind === "toggle") return model.get("value") ? 1 : 0;
  const k = (model.get("value") - grid.min) / grid.step;
  const i = Math.round(k);
  return Math.abs(k - i) > 1e-6 || i < 0 || i >= grid.count ? -1 : i;
}

function bytesOf(view) {
  if (view instanceof ArrayBuffer) return view;
  return view.buffer.slice(view.byteOffset, view.byteOffset + view.byteLength);
}

const MIME = { png: "image/png", jpeg: "image/jpeg" };

async function render({ model, el, host }) {
  const player = createPlayer(el, { width: model.get("width"), height: model.get("height"),
                                    window: model.get("window") });
  const fromModel = () => {
    const data = model.get("frame");
    if (!data || !data.byteLength) return;
    const format = model.get("frame_format");
    player.offer(new Blob([bytesOf(data)], { type: MIME[format] }), model.get("frame_key"), format);
  };
  model.on("change:frame_seq", fromModel);   // every frame sent, even the same bytes again
  fromModel();
  model.on("msg:custom", (msg, buffers) => {
    if (msg.kind !== "frames") return;
    const blobs = buffers.map((b) => new Blob([bytesOf(b)], { type: "image/jpeg" }));
    player.addFrames(msg.gen, msg.indexes, blobs);
  });

  if (model.get("orbit")) attachOrbit(model, player.canvas);
  const grid = model.get("grid");
  const ref = model.get("main");
  if (ref && grid && grid.kind) {
    // the main control's own model: its local changes (a drag in this page) paint cached frames at once
    const id = String(ref).replace(/^IPY_MODEL_/, "");
    const control = model.widget_manager ? await model.widget_manager.get_model(id)
                                         : await host.getModel(`anywidget:${id}`);
    const onMain = () => player.show(indexOf(grid, control));
    player.state.current = indexOf(grid, control);
    control.on(grid.kind === "choice" ? "change:index" : "change:value", onMain);
  }
  model.send({ kind: "ready" });                      // the kernel starts filling the cache
}

// camera drags: deltas gathered while one message is in flight (the kernel answers each with a frame)
function attachOrbit(model, canvas) {
  let last = null, dx = 0, dy = 0, inflight = false;
  const flush = () => {
    if (inflight || (dx === 0 && dy === 0)) return;
    inflight = true;
    const msg = { kind: "drag", dx, dy };
    dx = 0; dy = 0;
    model.send(msg, { iopub: { status: (m) => {
      if (m.content.execution_state === "idle") { inflight = false; flush(); }
    } } });
    setTimeout(() => { inflight = false; }, 500);        // never stuck if no status comes back
  };
  canvas.addEventListener("pointerdown", (e) => {
    last = [e.clientX, e.clientY];
    canvas.setPointerCapture(e.pointerId);
    e.preventDefault();
  });
  canvas.addEventListener("pointermove", (e) => {
    if (!last) return;
    dx += e.clientX - last[0];
    dy += e.clientY - last[1];
    last = [e.clientX, e.clientY];
    flush();
  });
  const end = () => {
    if (!last) return;
    last = null;
    flush();
    model.send({ kind: "release" });
  };
  canvas.addEventListener("pointerup", end);
  canvas.addEventListener("pointercancel", end);
}

export default { render };
