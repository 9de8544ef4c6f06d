"""Chapter 02 benchmark: the blending figures' frame cost at 512x512, render + readback + JPEG encode.

The main row is the translucent-objects figure as a slider moves (the opaque pass is drawn once per view and
copied under the translucent pass); the other rows are the same figure while orbiting (opaque pass redrawn
every frame), its weighted-OIT view, the blend explorer (225 factor pairs) and the billboard figure.
Target from the issue: median 10 ms or less on 2 CPU cores with llvmpipe, for the main row. Nothing is asserted.
"""
from __future__ import annotations

import itertools
import os

import numpy as np

from common import figure, stats, table, time_frames

SIZE = (512, 512)
TARGET_MS = 10.0
N = 200


def _row(name, ms, target):
    """(figure, median, p95, best, target, within): the best frame shows the cost without the neighbours' load."""
    med, p95 = stats(ms)
    return (name, med, p95, float(np.min(ms)), target, "yes" if med <= target else "NO")


def main():
    from glfx import blending as B, gpu, scene, viewer

    glass = figure(B.GlassFigure(SIZE))
    cam = glass.camera
    alphas = itertools.cycle([0.2 + 0.6 * k / 50 for k in range(50)])
    azimuths = itertools.cycle(range(0, 360, 2))

    def slider():
        viewer.encode_jpeg(glass.render_direct(alpha=next(alphas), order="as listed"))

    def orbit():
        glass.camera = scene.Camera.orbit(next(azimuths), 18, 5.0, target=(0.0, 0.5, 0.0))
        viewer.encode_jpeg(glass.render_direct(order="back to front"))
        glass.camera = cam

    def oit():
        viewer.encode_jpeg(glass.render_direct(alpha=next(alphas), view="weighted OIT"))

    explorer = figure(B.ExplorerFigure(cell=32, gap=2))
    src_alphas = itertools.cycle([k / 40 for k in range(41)])

    def explore():
        viewer.encode_jpeg(explorer.render_direct(equation="ADD", src_alpha=next(src_alphas)))

    trees = figure(B.BillboardFigure(SIZE))
    thresholds = itertools.cycle([0.1 + 0.8 * k / 40 for k in range(41)])

    def billboards():
        viewer.encode_jpeg(trees.render_direct(mode="blend + alpha test", threshold=next(thresholds)))

    rows = [
        _row("glass figure, slider move (main)", time_frames(slider, N), TARGET_MS),
        _row("glass figure, orbit (opaque redrawn)", time_frames(orbit, N), TARGET_MS),
        _row("glass figure, weighted OIT view", time_frames(oit, N), TARGET_MS),
        _row("blend explorer, 225 pairs", time_frames(explore, N), TARGET_MS),
        _row("billboards, blend + alpha test", time_frames(billboards, N), TARGET_MS),
    ]
    info = gpu.info()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    table(f"02 blending: frame cost at {SIZE[0]}x{SIZE[1]}, {N} frames, render + readback + JPEG "
          f"({info['renderer']}; target median <= {TARGET_MS:g} ms on 2 CPU cores for the main row; "
          f"load average {load:.1f} on {os.cpu_count()} CPUs)", rows,
          ("figure", "median ms", "p95 ms", "best ms", "target ms", "within"))


if __name__ == "__main__":
    main()
