"""Chapter 05: frame cost of the stencil figures at 512x512 (render, readback of colour and stencil, JPEG)."""
from __future__ import annotations

import itertools
import os

from common import figure, frame_row, stats, table, time_frames

from glfx import images, stencil, viewer

TARGET_MS = 10.0


def _cycle(render, settings):
    it = itertools.cycle(settings)

    def frame():
        viewer.encode_jpeg(render(**next(it)))

    return frame


def cpu_ms(fn, n: int = 100) -> float:
    """CPU time of the whole process (every llvmpipe thread) per frame, ms: less sensitive to a busy machine."""
    import time

    fn()
    t = time.process_time()
    for _ in range(n):
        fn()
    return (time.process_time() - t) * 1000 / n


def main(n: int = 200) -> None:
    ex = figure(stencil.ExplorerFigure(size=(512, 512)))
    ex_settings = [dict(func=f, ref=r, zpass=op, pattern=p)
                   for f, r, op, p in zip(stencil.FUNCTIONS * 4, [0, 1, 2, 3] * 8, stencil.OPERATIONS * 4,
                                          stencil.PATTERNS * 8)]
    sc_fig = figure(stencil.ScenarioFigure(size=(512, 512)))
    sc = sc_fig.source
    sc_settings = [dict(step=s, stencil=u) for s in range(1, 6) for u in (True, False)]
    rows = []
    for name, fn in (("05 stencil explorer (func/op/ref/mask)", _cycle(ex.render_direct, ex_settings)),
                     ("05 five-step scenario", _cycle(sc_fig.render_direct, sc_settings)),
                     ("05 scenario, step 5 only", _cycle(sc_fig.render_direct, [dict(step=5)]))):
        rows.append(frame_row(name, time_frames(fn, n=n), TARGET_MS) + (cpu_ms(fn, n // 2),))
    parts = {}
    t = sc.renderer.target
    parts["scenario draw, 5 steps"] = time_frames(lambda: (sc.draw(5), t.read()), n=n // 2)
    frame = sc.render(step=5)
    parts["read colour + stencil + depth"] = time_frames(lambda: (t.read(), t.read_stencil(), t.read_depth()),
                                                         n=n // 2)
    s = t.read_stencil()
    parts["stencil_image"] = time_frames(lambda: images.stencil_image(s, vmax=2), n=n // 2)
    parts[f"JPEG encode ({frame.shape[1]}x{frame.shape[0]})"] = time_frames(lambda: viewer.encode_jpeg(frame), n=n // 2)
    table("Chapter 05 figures at 512x512 (ms per frame, including readback and JPEG encode)", rows,
          ("figure", "median", "p95", "target", "within", "cpu ms"))
    table("Chapter 05 scenario frame, by part (ms)", [(k, *stats(v)) for k, v in parts.items()],
          ("part", "median", "p95"))
    print(f"(load average while measuring: {' '.join(f'{x:.1f}' for x in os.getloadavg())} on {os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
