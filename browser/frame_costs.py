"""What one interactive frame costs, step by step, in a real JupyterLab page (issue 24, point 3: measure first).

For one figure: the kernel's render (antialiased, drafted single-sample, and drafted at half the resolution by the
same figure class made at half its size), its encoding (JPEG as the viewer sends it, or raw RGBA bytes), the
transfer of those bytes from the kernel to the page (the round trip of a probe widget's message with the frame as
its binary buffer, less the round trip of an empty one), the page's decoding (createImageBitmap of the JPEG, or an
ImageData over the raw bytes) and its painting on a canvas of the figure's size (drawImage, or putImageData; a half
resolution frame upscaled) up to the next animation frame. Medians over the rounds, the options interleaved within
each round so that a change in the machine's load spreads over all of them.

    python browser/bench_browser.py --costs [--rounds 30] [00_introduction 01_fog]
"""
from __future__ import annotations

import numpy as np

PROBE_JS = r"""
const DECODE = { premultiplyAlpha: "none", colorSpaceConversion: "none" };
function render({ model, el }) {
  const waiting = new Map();
  let seq = 0;
  model.on("msg:custom", (msg, buffers) => {
    const done = waiting.get(msg.seq);
    if (done) { waiting.delete(msg.seq); done(performance.now(), buffers[0]); }
  });
  const canvas = document.createElement("canvas");
  canvas.width = model.get("width"); canvas.height = model.get("height");
  el.appendChild(canvas);
  const ctx = canvas.getContext("2d", { alpha: false });
  const frame = () => new Promise((r) => requestAnimationFrame(() => r(performance.now())));
  const ping = (what) => new Promise((resolve) => {
    const s = ++seq, t0 = performance.now();
    waiting.set(s, (t, buffer) => resolve({ ms: t - t0, buffer }));
    model.send({ kind: "ping", what, seq: s });
  });
  async function decodeJpeg(bytes, how) {
    const blob = new Blob([bytes], { type: "image/jpeg" });
    if (how === "bitmap") return createImageBitmap(blob, DECODE);
    if (how === "bitmap-default") return createImageBitmap(blob);
    if (how === "img") {
      const img = new Image();
      img.src = URL.createObjectURL(blob);
      await img.decode();
      URL.revokeObjectURL(img.src);
      return img;
    }
    const dec = new ImageDecoder({ data: bytes, type: "image/jpeg" });
    const { image } = await dec.decode();
    dec.close();
    return image;
  }
  // one frame of option `what`: [round trip, decode, paint] in ms
  async function one(what, w, h, how = "bitmap") {
    const got = await ping(what);
    if (what === "empty") return [got.ms, 0, 0];
    const b = got.buffer, bytes = b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);
    let t = performance.now(), image;
    if (what.startsWith("jpeg")) image = await decodeJpeg(bytes, how);
    else image = new ImageData(new Uint8ClampedArray(bytes), w, h);
    const decode = performance.now() - t;
    t = performance.now();
    if (image instanceof ImageData) {
      if (w === canvas.width) ctx.putImageData(image, 0, 0);
      else {
        const small = new OffscreenCanvas(w, h);
        small.getContext("2d").putImageData(image, 0, 0);
        ctx.drawImage(small, 0, 0, canvas.width, canvas.height);
      }
    } else {
      ctx.drawImage(image, 0, 0, canvas.width, canvas.height);
      if (image.close) image.close();
    }
    const painted = await frame();
    return [got.ms, decode, painted - t];
  }
  window.glfxProbe = { ping, one };
}
export default { render };
"""

# kernel side: a probe widget that answers each ping with the bytes of one option; the figure's frames rendered in
# full, drafted, and drafted at half the resolution; their encodings, timed
KERNEL = """
import anywidget as _aw, traitlets as _t, numpy as _np, time as _time
from glfx import controls as _gc
from glfx.encode import encode_jpeg as _ej
_cf = _glfx_figs[{index}]
_H, _W = _cf.frame.shape[:2]
class _GlfxProbe(_aw.AnyWidget):
    _esm = {js!r}
    width = _t.Int(_W).tag(sync=True)
    height = _t.Int(_H).tag(sync=True)
_probe = _GlfxProbe()
_probe_frames = {{}}
_probe.on_msg(lambda _w, c, _b: _w.send({{"kind": "pong", "seq": c["seq"]}}, [_probe_frames.get(c["what"], b"")]))
_probe.add_class("glfx-probe")
def _ms(fn, n={n}):
    fn(); out = []
    for _i in range(n):
        _a = _time.perf_counter(); fn(); out.append((_time.perf_counter() - _a) * 1000)
    return float(_np.median(out))
def _opaque(frame):
    _f = _np.array(frame); _f[..., 3] = 255
    return _f.tobytes()
_half, _half_error = None, None
try:
    _half = type(_cf.source)(size=(_W // 2, _H // 2))
except Exception as _e:
    _half_error = repr(_e)
_kw = _gc.render_values(_cf.specs, _cf.values)
if _cf.camera is not None:
    _kw["camera"] = _cf.camera
def _half_draft():
    _half.set_draft(True)
    try:
        return _half.render(**_kw)
    finally:
        _half.set_draft(False)
_d = _cf.render_draft()
_out = dict(full=_ms(_cf.render_direct), draft=_ms(_cf.render_draft), jpeg=_ms(lambda: _ej(_d, _cf.quality)),
            raw=_ms(lambda: _opaque(_d)), w=_W, h=_H, half_error=_half_error)
_probe_frames.update(empty=b"", jpeg=_ej(_d, _cf.quality), raw=_opaque(_d))
if _half is not None and hasattr(_half, "set_draft"):
    _hd = _half_draft()
    _out.update(half=_ms(_half_draft), jpeg_half=_ms(lambda: _ej(_hd, _cf.quality)), raw_half=_ms(lambda: _opaque(_hd)),
                hw=_hd.shape[1], hh=_hd.shape[0])
    _probe_frames.update({{"jpeg-half": _ej(_hd, _cf.quality), "raw-half": _opaque(_hd)}})
_out["bytes"] = {{k: len(v) for k, v in _probe_frames.items()}}
display(_probe)
"""

COLUMNS = ("figure", "size", "option", "render ms", "encode ms", "bytes", "transfer ms", "decode ms", "paint ms",
           "total ms")


def measure(nb, fig, rounds: int = 30) -> list:
    """Rows of COLUMNS for one figure: each way of sending a drag's frame, its cost step by step (medians)."""
    nb.append_cell(KERNEL.format(index=fig["index"], js=PROBE_JS, n=max(10, rounds // 2)))
    k = nb.kernel.run("_out = _out")
    nb.page.wait_for_function("() => window.glfxProbe !== undefined", timeout=30_000)
    full = (k["w"], k["h"])
    options = [("jpeg", *full, "bitmap"), ("jpeg", *full, "bitmap-default"), ("jpeg", *full, "img"),
               ("jpeg", *full, "decoder"), ("raw", *full, "-")]
    if "half" in k:
        options += [("jpeg-half", k["hw"], k["hh"], "bitmap"), ("raw-half", k["hw"], k["hh"], "-")]
    options.append(("empty", 0, 0, "-"))
    times = {o: [] for o in options}
    for _ in range(rounds):
        for o in options:
            times[o].append(nb.page.evaluate("([what, w, h, how]) => glfxProbe.one(what, w, h, how)", list(o)))
    empty = float(np.median([t[0] for t in times[options[-1]]]))
    rows = []
    size = f"{k['w']}x{k['h']}"
    decoders = {"bitmap": "createImageBitmap", "bitmap-default": "createImageBitmap (default options)",
                "img": "<img>.decode()", "decoder": "ImageDecoder"}
    for o in options[:-1]:
        what, w, h, how = o
        t = np.array(times[o])
        render = k["half"] if what.endswith("half") else k["draft"]
        encode = k["jpeg_half" if what == "jpeg-half" else "raw_half" if what == "raw-half" else what]
        transfer, decode, paint = max(0.0, float(np.median(t[:, 0])) - empty), *np.median(t[:, 1:], axis=0)
        label = {"jpeg": f"JPEG, draft, {decoders.get(how)}", "raw": "raw RGBA, draft, putImageData",
                 "jpeg-half": f"JPEG, half-resolution draft ({w}x{h}) upscaled",
                 "raw-half": f"raw RGBA, half-resolution draft ({w}x{h}), putImageData + upscale"}[what]
        rows.append((fig["title"], size, label, render, encode, k["bytes"][what], transfer, float(decode),
                     float(paint), render + encode + transfer + float(decode) + float(paint)))
    rows.append((fig["title"], size, "antialiased render, for reference", k["full"], "-", "-", "-", "-", "-", "-"))
    rows.append((fig["title"], size, "empty message round trip", "-", "-", 0, empty, "-", "-", "-"))
    if k.get("half_error"):
        rows.append((fig["title"], size, f"no half-resolution figure: {k['half_error'][:60]}", *["-"] * 7))
    nb.page.evaluate("() => { const nb = glfx.nb(); nb.model.sharedModel.deleteCell(nb.model.cells.length - 1); }")
    return rows
