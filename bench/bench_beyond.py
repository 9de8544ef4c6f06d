"""Chapter 07: planar projection, shadow volumes and shadow maps on one scene (512x512): each technique's passes,
fill (fragments rasterised, counted by occlusion queries with every test off) and milliseconds; each artefact's
pixel count with and without its fix; each figure's frame cost. Prints tables, asserts nothing."""
from __future__ import annotations

import os
import time

import numpy as np

from common import frame_row, stats, table, time_frames

SIZE = (512, 512)
TARGET_MS = 10.0   # the other chapters' interactive target (issue 5); 07's figures draw two to six frames each


def techniques(n: int) -> None:
    from glfx import beyond, gpu, scene

    r = scene.Renderer(SIZE)
    t = beyond.Techniques(r)
    cam = t.scene.camera
    for kind in beyond.LIGHT_KINDS:
        light = beyond.light_at(kind)
        rows = []
        for name in beyond.TECHNIQUES:
            f = t.frame(name, cam, light)
            cpu = time.process_time()
            ms = time_frames(lambda: (t.draw(name, cam, light), r.read()), n=n, warmup=3)
            cpu_ms = (time.process_time() - cpu) * 1000 / (n + 3)
            med, p95 = stats(ms)
            rows.append((name, len(f.passes), f.fill, med, p95, cpu_ms,
                         " | ".join(f"{n_px}" for _label, n_px in f.passes)))
        table(f"Chapter 07, one scene, {kind} light, {SIZE[0]}x{SIZE[1]}, {n} frames, "
              f"{gpu.info().get('renderer', '?')}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}",
              rows, ("technique", "passes", "fill (fragments)", "median ms", "p95 ms", "CPU ms/frame",
                     "fragments, pass by pass"))
    t.close()
    r.close()


def _pair(fig, broken: dict, fixed: dict, key: str) -> tuple:
    """(count with the artefact, count with its fix) from a figure's last numbers."""
    values = {sp["name"]: sp["value"] for sp in fig.controls()}
    cam = {"camera": fig.camera} if fig.camera is not None else {}
    fig.render(**{**values, **cam, **broken})
    a = fig.last[key]
    fig.render(**{**values, **cam, **fixed})
    return a, fig.last[key]


def artefacts() -> None:
    from glfx import beyond, volumes

    rows = []
    inside, far, glass, maps = (beyond.InsideFigure(SIZE), beyond.FarPlaneFigure(SIZE), beyond.GlassFigure(SIZE),
                                beyond.MapFigure(SIZE))
    rows.append(("eye inside a volume: z-pass", "z-fail", *_pair(inside, {"method": "zpass"}, {"method": "zfail"},
                                                                 "wrong")))
    rows.append(("far plane at 11 clips z-fail (lamp)", "far plane at infinity",
                 *_pair(far, {"infinite": False}, {"infinite": True}, "wrong")))
    for what, leak in (("no front cap (lamp, z-fail)", {"front_cap": False}),
                       ("no back cap (lamp, z-fail)", {"back_cap": False}),
                       ("24 silhouette edges lost", {"lost_edges": 24})):
        rows.append((what, "watertight volumes", *_pair(glass, leak, {}, "leak")))
    passes = beyond.Techniques(maps.renderer, maps.scene)
    cam, light = maps.camera, beyond.light_at("point")
    one = {}
    for wrap in (False, True):
        passes.draw("shadow volumes", cam, light, volume_settings=volumes.Settings(wrap=wrap))
        one[wrap] = maps.renderer.read()
    rows.append(("one pass, INCR / DECR (lamp, z-fail)", "INCR_WRAP / DECR_WRAP",
                 int(beyond.different(one[False], maps.reference(cam, light)).sum()),
                 int(beyond.different(one[True], maps.reference(cam, light)).sum())))
    passes.close()
    good = {"log_bias": 0.0, "slope": 1.0}
    for what, bad, key in (("shadow acne: no bias", {"log_bias": -2.0, "slope": 0.0}, "too dark"),
                           ("peter-panning: bias 316 texels", {"log_bias": 2.5, "slope": 0.0}, "too bright")):
        a, b = _pair(maps, bad, good, "counts")
        rows.append((what, "1 texel + slope 1", a[key], b[key]))
    for what, bad, fix, fixname in (("aliasing: 64-texel map", {**good, "resolution": 64},
                                     {**good, "resolution": 2048}, "2048 texels"),
                                    ("aliasing: 64-texel map", {**good, "resolution": 64},
                                     {"log_bias": 0.3, "slope": 2.0, "resolution": 64, "pcf": 5},
                                     "PCF 5 x 5, bias 2 + slope 2 (a soft edge, not the hard one)")):
        a, b = _pair(maps, bad, fix, "counts")
        rows.append((what + " (dark + bright)", fixname, a["too dark"] + a["too bright"],
                     b["too dark"] + b["too bright"]))
    cmp_fig = beyond.CompareFigure((3 * SIZE[0] + 8, SIZE[1]))
    cmp_fig.render(camera=cmp_fig.camera)
    planar = cmp_fig.last["counts"]["planar projection"]["too bright"]
    rows.append(("planar projection: wall, cube, torus unshadowed", "shadow volumes / maps", planar,
                 cmp_fig.last["counts"]["shadow maps"]["too bright"]))
    for f in (inside, far, glass, maps, cmp_fig):
        f.close()
    table(f"Chapter 07 artefacts, {SIZE[0]}x{SIZE[1]}, pixels that differ by more than {beyond.THRESHOLD}/255 from "
          "the watertight z-fail volumes", rows, ("artefact", "fix", "pixels", "pixels with the fix"))


def figures(n: int) -> None:
    from glfx import beyond

    rows = []
    for cls in (beyond.PassesFigure, beyond.InsideFigure, beyond.FarPlaneFigure, beyond.GlassFigure,
                beyond.MapFigure, beyond.CompareFigure):
        fig = cls(SIZE) if cls is not beyond.CompareFigure else cls((3 * 340 + 8, 400))
        values = {sp["name"]: sp["value"] for sp in fig.controls()}
        cam = {"camera": fig.camera} if fig.camera is not None else {}
        main = fig.main
        spec = next(sp for sp in fig.controls() if sp["name"] == main)
        sweep = np.linspace(spec["min"], spec["max"], 7) if spec["type"] in ("float", "int") else [spec["value"]]
        k = [0]

        def frame():
            k[0] += 1
            v = sweep[k[0] % len(sweep)]
            fig.render(**{**values, main: int(v) if spec["type"] == "int" else v}, **cam)
        rows.append(frame_row(f"{cls.__name__} (dragging {main})", time_frames(frame, n=n, warmup=2), TARGET_MS))
        fig.close()
    table(f"Chapter 07 figures: render while the main control moves, load {os.getloadavg()[0]:.1f}", rows,
          ("figure", "median ms", "p95 ms", "target ms", "within"))


def main(n: int = 20) -> None:
    techniques(n)
    artefacts()
    figures(max(5, n // 2))


if __name__ == "__main__":
    main()
