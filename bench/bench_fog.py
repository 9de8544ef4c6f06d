"""Chapter 01 fog: the figure's frame cost at 512 x 512 (render + readback + f(z) panel + JPEG), and its variants."""
from __future__ import annotations

import os

import numpy as np

from common import figure, frame_row, table, time_frames

TARGET_MS = 10.0
FRAMES = 200


def main() -> None:
    from glfx import fog, viewer

    fig = figure(fog.FogFigure(size=(512, 512)))   # the notebook's figure, as built there
    demo = fig.source
    ranges = {"density": np.linspace(0.02, 0.2, FRAMES), "mist_density": np.linspace(0.2, 4.0, FRAMES),
              "turn": np.linspace(-40, 40, FRAMES)}       # within the figure's slider ranges

    def sweep(name, **values):
        """A slider (density, mist_density) or the camera (turn) moving every frame, through the figure's render."""
        i = [0]

        def frame():
            k = i[0] % FRAMES
            i[0] += 1
            moving = {name: float(ranges[name][k])}
            viewer.encode_jpeg(fig.render_direct(**values, **moving))

        return frame

    cases = [
        ("fog figure: density slider (EXP2)", "density", {}),
        ("fog figure: camera turning (EXP2)", "turn", {}),
        ("fog figure: culling on, pixel count", "density", {"cull": True}),
        ("fog figure: per vertex, 80 x 80 floor", "turn", {"per_vertex": True, "fine_floor": True}),
        ("fog figure: radial distance", "turn", {"distance": "radial"}),
        ("fog figure: height fog", "mist_density", {"distance": "height", "mode": "GL_EXP"}),
    ]
    rows = []
    for label, moving, values in cases:
        ms = time_frames(sweep(moving, **values), n=FRAMES)
        rows.append(_row(label, ms))

    def render_only():
        demo.render(panel=False, turn=0.0)
        demo.renderer.ctx.finish()

    ms = time_frames(render_only, n=FRAMES)
    rows.append(_row("fog scene alone (render + readback)", ms))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    table(f"01 fog: frame cost, {FRAMES} frames at 512x512 render + 384x512 f(z) panel, JPEG included "
          f"(target: median <= {TARGET_MS:g} ms on 2 CPU cores, llvmpipe; load average {load:.1f} "
          f"on {os.cpu_count()} cores)",
          rows, ("figure", "median ms", "p95 ms", "best ms", "target ms", "within"))


def _row(name, ms):
    """frame_row with the best frame added: on a shared machine the median also measures the neighbours."""
    name, med, p95, target, ok = frame_row(name, ms, TARGET_MS)
    return (name, med, p95, float(np.min(ms)), target, ok)


if __name__ == "__main__":
    main()
