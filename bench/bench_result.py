"""Chapter 06 benchmark: the final scene at 512x512, all five passes, plus readback and JPEG encode.

Prints median and p95 over 200 frames of the figure's render function (glfx.result.ResultFigure), with the
tricks on, with fog over everything, and with the artefact counts (one more readback: the stencil buffer).
Target: median 25 ms or less on 2 CPU cores with llvmpipe. Nothing is asserted.
"""
from __future__ import annotations

from common import figure, frame_row, table, time_frames

SIZE = (512, 512)
TARGET_MS = 25.0


def main(n: int = 200) -> None:
    from glfx import gpu, result, scene, viewer

    sc = result.final_scene()
    renderer = scene.Renderer(SIZE)
    fast = figure(result.ResultFigure(renderer=renderer, scene=sc, count=False)).render_direct
    counted = figure(result.ResultFigure(renderer=renderer, scene=sc, count=True)).render_direct
    cases = [
        ("final scene, 5 passes + readback + JPEG", lambda: viewer.encode_jpeg(fast())),
        ("  ... with fog over everything", lambda: viewer.encode_jpeg(fast(fog=True))),
        ("  ... with artefact counts (stencil readback)", lambda: viewer.encode_jpeg(counted(fog=True))),
    ]
    rows = [frame_row(name, time_frames(fn, n), TARGET_MS) for name, fn in cases]
    info = gpu.info()
    tris = renderer.stats["triangles"]
    table(f"06 result: frame cost at {SIZE[0]}x{SIZE[1]} ({info.get('renderer', '?')}, {tris} triangles, "
          f"{renderer.stats['passes']} passes)", rows, ("figure", "median ms", "p95 ms", "target ms", "within"))


if __name__ == "__main__":
    main()
