"""Foundation benchmark: the lit demo scene at 512x512 through the viewer.

Prints: per-frame render / readback / encode cost (median, p95 over 200 frames); the viewer's update against
the `ipywidgets.interact` + matplotlib `imshow` cell a notebook author would write; memory after 10 000 control
updates against memory after 100. Targets are printed beside the numbers; nothing is asserted.
"""
from __future__ import annotations

import asyncio
import gc
import os

import numpy as np
import psutil

from common import stats, table, time_frames

SIZE = (512, 512)


def _world(samples: int = 0):
    from glfx import scene

    demo = scene.demo_scene()
    renderer = scene.Renderer(SIZE, samples=samples)

    def render(light_azimuth=30.0, camera=None):
        a = np.radians(light_azimuth)
        light = scene.Light.directional((np.sin(a), 1.5, np.cos(a)))   # towards the light
        return renderer.render(demo.everything, camera or demo.camera, [light])

    return demo, renderer, render


def frame_split(samples: int = 0, draft: bool = False):
    from glfx import gpu, scene, viewer

    demo, renderer, _ = _world(samples)
    renderer.target.set_draft(draft)
    light = [scene.Light.directional((0.5, 1.5, 0.8))]
    ctx = gpu.context()
    state = {"frame": None}

    def render_only():
        renderer.clear((0.1, 0.1, 0.12, 1.0))
        renderer.draw(demo.everything, demo.camera, light)
        ctx.finish()

    def readback():
        state["frame"] = renderer.read()

    def encode():
        viewer.encode_jpeg(state["frame"], 85)

    def whole():
        render_only()
        readback()
        encode()

    render_only()
    readback()
    rows = []
    for name, fn in (("render (clear + draw + glFinish)", render_only), ("readback (glReadPixels + flip)", readback),
                     ("encode (JPEG q85)", encode), ("render + readback + encode", whole)):
        med, p95 = stats(time_frames(fn, 200))
        rows.append((name, med, p95, "10.0 (whole)" if name.startswith("render +") else ""))
    tris = sum(o.mesh.triangle_count for o in demo.everything)
    aa = (f", {samples}x multisampled (resolved on readback)" if samples and not draft else
          f", {samples}x multisampled target drafting single-sample (a dragged frame)" if samples else ", single-sample")
    table(f"core: lit demo scene, {tris} triangles, {SIZE[0]}x{SIZE[1]}{aa}, {gpu.info()['renderer']}", rows,
          ("stage", "median ms", "p95 ms", "target ms"))
    return rows[-1][1]


def antialiasing():
    """What the chapter figures' 4x multisampling costs a frame of the demo scene (render + resolve + readback +
    JPEG), against the single-sample frame the pixel-exact paths keep, and the drafted frame a figure draws while
    a control is dragged (single-sample into the same target; the frame at rest is drawn again antialiased)."""
    from glfx.figures import DISPLAY_SAMPLES

    single = frame_split(0)
    multi = frame_split(DISPLAY_SAMPLES)
    drafted = frame_split(DISPLAY_SAMPLES, draft=True)
    table("antialiasing: the cost of a displayed frame", [
        ("single-sample (pixel-exact paths)", single, "10.0"),
        (f"{DISPLAY_SAMPLES}x multisampled: the frame at rest (PNG, once)", multi, "-"),
        (f"{DISPLAY_SAMPLES}x multisampled target, drafted: a dragged frame (JPEG)", drafted, "10.0"),
        ("cost of antialiasing, once per rest", multi - single, ""),
    ], ("frame", "median ms", "target ms"))


def _viewer_update_ms(n=200):
    from glfx import viewer

    demo, _, render = _world()
    fig = viewer.Figure(render, [viewer.slider("light_azimuth", 0.0, 360.0, 30.0)], camera=demo.camera)
    values = np.linspace(0, 360, n + 10)

    async def run():
        out = []
        import time

        for i, v in enumerate(values):
            t = time.perf_counter()
            fig.controls["light_azimuth"].value = float(v)   # render + JPEG, as during a drag
            if i >= 10:
                out.append((time.perf_counter() - t) * 1000)
        return np.array(out)

    return asyncio.run(run())


def _interact_update_ms(n=200):
    import ipywidgets
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from IPython.core.pylabtools import print_figure

    demo, _, render = _world()

    def show(light_azimuth=30.0):
        # the cell a notebook author writes; plt.show() under the inline backend is IPython's print_figure
        fig, ax = plt.subplots(figsize=(5.12, 5.12), dpi=100)
        ax.imshow(render(light_azimuth))
        ax.axis("off")
        print_figure(fig, "png", bbox_inches="tight")
        plt.close(fig)

    w = ipywidgets.interactive(show, light_azimuth=(0.0, 360.0))
    w.clear_output = False  # outside a kernel, clear_output would only print terminal escapes
    slider = w.children[0]
    values = np.linspace(0, 360, n + 5)
    import time

    out = []
    for i, v in enumerate(values):
        t = time.perf_counter()
        slider.value = float(v)
        if i >= 5:
            out.append((time.perf_counter() - t) * 1000)
    return np.array(out)


def baseline():
    ours = _viewer_update_ms(200)
    theirs = _interact_update_ms(200)
    rows = [("glfx.viewer.Figure (render + JPEG)", *stats(ours)),
            ("ipywidgets.interact + plt.imshow (PNG)", *stats(theirs))]
    ratio = stats(theirs)[0] / stats(ours)[0]
    table("core: one control update, viewer vs the interact + imshow baseline", rows,
          ("route", "median ms", "p95 ms"))
    print(f"speed-up (median): {ratio:.1f}x   (target: >= 10x)")


def memory():
    from glfx import viewer

    demo, _, render = _world()
    fig = viewer.Figure(render, [viewer.slider("light_azimuth", 0.0, 360.0, 30.0)], camera=demo.camera)
    proc = psutil.Process(os.getpid())

    async def run(n, start):
        for i in range(start, n):
            fig.controls["light_azimuth"].value = float((i * 7.3) % 360)
            if i % 16 == 0:
                fig.orbit(1.0, 0.0)

    asyncio.run(run(100, 0))
    gc.collect()
    after_100 = proc.memory_info().rss / 2**20
    asyncio.run(run(10_000, 100))
    gc.collect()
    after_10k = proc.memory_info().rss / 2**20
    table("core: memory (RSS) of the process", [("after 100 updates", after_100), ("after 10 000 updates", after_10k),
                                                ("growth", after_10k - after_100)], ("when", "MiB"))
    print(f"growth {after_10k - after_100:.1f} MiB   (target: within 20 MiB)")


def main():
    antialiasing()
    baseline()
    memory()


if __name__ == "__main__":
    main()
