"""Chapter 03 frame cost: the shadow figure's render function at 512x512, readback and JPEG encode included."""
from __future__ import annotations

import os
import time

from common import figure, frame_row, table, time_frames

TARGET_MS = 10.0  # issue 5: median 10 ms or less on 2 CPU cores with llvmpipe


def main(n: int = 200) -> None:
    from glfx import gpu, shadows, viewer

    fig = figure(shadows.ShadowFigure((512, 512)))
    r, render = fig.source.renderer, fig.render_direct
    defaults = shadows.ShadowFigure.defaults()
    cases = [
        ("03 shadows figure: all tricks on", defaults),
        ("03 shadows figure: point light", {**defaults, "light": "point"}),
        ("03 shadows figure: every trick off", {**defaults, "zfight": "none", "stencil": False,
                                                "stencil_once": False, "skip_behind": False, "cull_back": False}),
        ("03 shadows figure: translucent", {**defaults, "style": "translucent"}),
    ]
    rows = []
    for name, values in cases:
        cpu = time.process_time()
        ms = time_frames(lambda: viewer.encode_jpeg(render(**values)), n=n, warmup=10)
        cpu_ms = (time.process_time() - cpu) * 1000 / (n + 10)   # all threads of this process, llvmpipe's included
        rows.append((*frame_row(name, ms, TARGET_MS), cpu_ms))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    table(f"Chapter 03 shadows, 512x512, {n} frames, {r.stats['triangles']} triangles a frame, "
          f"{gpu.info().get('renderer', '?')}, {os.cpu_count()} CPUs, load average {load:.1f} at the end",
          rows, ("figure", "median ms", "p95 ms", "target ms", "within", "CPU ms/frame"))


if __name__ == "__main__":
    main()
