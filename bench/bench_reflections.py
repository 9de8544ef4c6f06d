"""Chapter 04 frame cost: the reflection figure at 512x512 (stencil, mirror pass, blended floor, real objects),
readback and JPEG encode included, as a slider moves. Prints; asserts nothing about time."""
from __future__ import annotations

import itertools
import os
import time

import numpy as np
from common import figure, frame_row, stats, table, time_frames

from glfx import gpu, reflections, viewer

TARGET_MS = 10.0
SIZE = (512, 512)
FRAMES = 200


def _timed(render, key, values, **fixed):
    cycle = itertools.cycle(values)

    def frame():
        viewer.encode_jpeg(render(**{key: next(cycle)}, **fixed))

    return time_frames(frame, n=FRAMES, warmup=10)


def main() -> None:
    floor = figure(reflections.FloorFigure(SIZE)).render_direct
    ms = _timed(floor, "reflectivity", np.linspace(0.2, 0.8, 37))
    rows = [frame_row("04 reflecting floor, all tricks on (main figure, the slides' order)", ms, TARGET_MS)]
    ms = _timed(floor, "reflectivity", np.linspace(0.2, 0.8, 37), order="objects first")
    rows.append(frame_row("04 reflecting floor, real objects first", ms, TARGET_MS))
    tilted = figure(reflections.TiltedFigure(SIZE)).render_direct
    med, p95 = stats(_timed(tilted, "tilt", np.linspace(-30, 30, 41)))
    rows.append(("04 tilted mirror (slider)", med, p95, "-", "-"))
    facing = figure(reflections.FacingFigure(SIZE)).render_direct
    for depth in (1, 3):
        cost = time_frames(lambda: viewer.encode_jpeg(facing(depth=depth)), n=FRAMES // 4, warmup=3)
        med, p95 = stats(cost)
        rows.append((f"04 two facing mirrors, depth {depth}", med, p95, "-", "-"))
    renderer = gpu.info()["renderer"]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    # CPU time per frame, which other processes on the machine do not inflate (llvmpipe shades in worker threads)
    vals = itertools.cycle(np.linspace(0.2, 0.8, 37))
    cpu_rows = []
    for order in reflections.ORDERS:
        t, p = time.thread_time(), time.process_time()
        for _ in range(FRAMES // 2):
            viewer.encode_jpeg(floor(reflectivity=next(vals), order=order))
        n = FRAMES // 2
        cpu_rows.append((f"04 reflecting floor, order: {order}", (time.thread_time() - t) * 1000 / n,
                         (time.process_time() - p) * 1000 / n))
    table(f"Chapter 04 reflections: frame cost at {SIZE[0]}x{SIZE[1]}, {FRAMES} frames, readback + JPEG "
          f"included ({renderer}, load average {load:.1f} on {os.cpu_count()} cores)",
          rows, ("figure", "median ms", "p95 ms", "target ms", "within target"))
    table("Chapter 04 reflections: CPU per frame (main thread: Python, vertices, binning; all threads: + shading)",
          cpu_rows, ("figure", "main thread ms", "all threads ms"))


if __name__ == "__main__":
    main()
