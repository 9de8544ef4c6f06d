"""Chapter 07's figures and side-by-side: the figure protocol, every control live or greyed with its reason, the
artefact counts with and without their fixes, and what each technique can shadow, in pixels.

The frames are small (SIZE) so the whole file stays quick; the counts are against the shadow volumes' frame, whose
stencil counts tests/test_volumes.py checks against numpy. A control "changes the picture" as in
tests/test_controls.py: more than 0.1 % of the pixels move by more than 2/255.
"""
import numpy as np
import pytest

from glfx import beyond as B, controls, scene, shadowmaps, viewer, volumes

SIZE = (192, 192)
FIGURES = {
    "PassesFigure": lambda: B.PassesFigure(SIZE),
    "InsideFigure": lambda: B.InsideFigure(SIZE),
    "FarPlaneFigure": lambda: B.FarPlaneFigure(SIZE),
    "GlassFigure": lambda: B.GlassFigure(SIZE),
    "MapFigure": lambda: B.MapFigure(SIZE),
    "CompareFigure": lambda: B.CompareFigure((3 * SIZE[0] + 8, SIZE[1])),
}


def defaults(fig):
    kw = {sp["name"]: sp["value"] for sp in fig.controls()}
    if getattr(fig, "camera", None) is not None:
        kw["camera"] = fig.camera
    return kw


def changed(a, b) -> bool:
    return a.shape != b.shape or (np.abs(a.astype(np.int16) - b).max(axis=-1) > 2).mean() > 0.001


@pytest.fixture(params=list(FIGURES), scope="module")
def figure(request):
    fig = FIGURES[request.param]()
    yield fig
    fig.close()


def test_each_figure_follows_the_protocol(figure):
    specs = [controls.check_spec(sp) for sp in figure.controls()]
    names = [sp["name"] for sp in specs]
    assert isinstance(figure.title, str) and figure.title and figure.main in names
    frame = figure.render(**defaults(figure))
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 4
    fig = viewer.Figure(figure)
    try:
        assert np.array_equal(fig.frame, frame), "the viewer's first frame is render(**defaults)"
        assert isinstance(figure.caption(), str)
    finally:
        fig.close(source=False)


def other_values(spec):
    if spec["type"] in ("float", "int"):
        return [v for v in (spec["min"], spec["max"]) if v != spec["value"]]
    if spec["type"] == "choice":
        return [o for o in spec["options"] if o != spec["value"]]
    return [not spec["value"]]


def test_every_control_changes_the_picture_where_the_figure_opens_or_is_greyed_with_its_reason(figure):
    base = defaults(figure)
    first = figure.render(**base)
    greyed = getattr(figure, "disabled", lambda **v: {})(**{k: v for k, v in base.items() if k != "camera"})
    for name, reason in greyed.items():
        assert isinstance(reason, str) and len(reason) > 10, f"{name} greyed without a reason"
    dead = []
    for spec in figure.controls():
        if spec["name"] in greyed:
            continue
        if not any(changed(first, figure.render(**{**base, spec["name"]: v})) for v in other_values(spec)):
            dead.append(spec["name"])
    assert not dead, f"{type(figure).__name__}: controls that change nothing and are not greyed: {dead}"


def test_greyed_controls_leave_the_frame_as_it_is(figure):
    base = defaults(figure)
    plain = {k: v for k, v in base.items() if k != "camera"}
    greyed = getattr(figure, "disabled", lambda **v: {})(**plain)
    first = figure.render(**base)
    for name in greyed:
        spec = next(sp for sp in figure.controls() if sp["name"] == name)
        for v in other_values(spec):
            assert not changed(first, figure.render(**{**base, name: v})), f"greyed {name}={v!r} changed the frame"


def test_greyed_reasons_reach_the_viewer_as_a_mapping():
    fig = B.FarPlaneFigure(SIZE)
    try:
        specs = {sp["name"]: sp for sp in fig.controls()}
        values = {k: v for k, v in defaults(fig).items() if k != "camera"}
        assert controls.disabled_controls(fig, specs, {**values, "infinite": False}) == {}
        reasons = controls.disabled_controls(fig, specs, {**values, "infinite": True})
        assert set(reasons) == {"far"} and "infinity" in reasons["far"]
        assert "<i>far</i>" in B.greyed_caption(reasons)
    finally:
        fig.close()


# ---------------------------------------------------------------------------------------------------------------
# The artefacts, each counted with and without its fix
# ---------------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def tech():
    r = scene.Renderer(SIZE)
    t = B.Techniques(r)
    yield t
    t.close()
    r.close()


def test_planar_projection_misses_the_shadows_off_the_floor_and_agrees_on_it(tech):
    sc = tech.scene
    light = B.light_at()
    frames = {n: tech.frame(n, sc.camera, light) for n in ("planar projection", "shadow volumes")}
    counts = B.artefacts({n: f.image for n, f in frames.items()})
    assert counts["shadow volumes"] == {"too dark": 0, "too bright": 0}
    assert counts["planar projection"]["too bright"] > 200, "the wall, the cube and the torus lose their shadows"
    tech.renderer.clear((0, 0, 0, 1))
    tech.renderer.draw([sc.floor], sc.camera, (), state=scene.RenderState(lighting=False,
                                                                          color_override=(1, 1, 1, 1)))
    tech.renderer.draw([o for o in sc.everything if o is not sc.floor], sc.camera, (),
                       state=scene.RenderState(lighting=False, color_override=(0, 0, 0, 1)))
    floor = tech.renderer.read()[..., 0] > 127
    differ = B.different(frames["planar projection"].image, frames["shadow volumes"].image) & floor
    assert differ.sum() <= 0.01 * floor.sum(), f"on the floor the two disagree on {differ.sum()} pixels"


def test_each_techniques_passes_and_fill_are_counted(tech):
    sc = tech.scene
    light = B.light_at()
    f = {n: tech.frame(n, sc.camera, light) for n in B.TECHNIQUES}
    assert [len(f[n].passes) for n in B.TECHNIQUES] == [4, 3, 2]
    assert all(n > 0 for t in f.values() for _label, n in t.passes)
    w, h = SIZE
    stencil = f["shadow volumes"].passes[1][1]
    assert stencil > 0.2 * w * h, "the volumes' stencil pass rasterises a screenful of fragments or more"
    coarse = tech.frame("shadow maps", sc.camera, light, map_settings=shadowmaps.Settings(resolution=64))
    assert coarse.passes[0][1] < f["shadow maps"].passes[0][1], "a coarser map costs fewer fragments"
    assert tech.timed("shadow volumes", sc.camera, light, repeats=1) > 0


def test_map_artefacts_shrink_with_their_fixes():
    fig = B.MapFigure(SIZE)
    try:
        def counts(**v):
            fig.render(**{**defaults(fig), **v})
            return fig.last["counts"]
        acne, fixed = counts(log_bias=-2.0, slope=0.0), counts(log_bias=0.0, slope=1.0)
        assert acne["too dark"] > 10 * max(fixed["too dark"], 1), (acne, fixed)
        panning = counts(log_bias=2.5, slope=0.0)
        assert panning["too bright"] > 5 * max(fixed["too bright"], 1), (panning, fixed)
        coarse, fine = counts(resolution=32, log_bias=0.0, slope=1.0), counts(resolution=1024, log_bias=0.0, slope=1.0)
        assert sum(coarse.values()) > 3 * max(sum(fine.values()), 1), (coarse, fine)
    finally:
        fig.close()


def test_volume_artefacts_are_counted_and_fixed():
    inside = B.InsideFigure(SIZE)
    far = B.FarPlaneFigure(SIZE)
    glass = B.GlassFigure(SIZE)
    try:
        inside.render(walk=0.5, method="zpass")
        assert inside.last["holding"] == ["sphere"] and inside.last["wrong"] > 0.2 * SIZE[0] * SIZE[1]
        inside.render(walk=0.5, method="zfail")
        assert inside.last["wrong"] == 0
        inside.render(walk=0.0, method="zpass")
        assert inside.last["holding"] == [] and inside.last["wrong"] == 0
        far.render(far=12.0, infinite=False, light="point", camera=far.camera)
        assert far.last["wrong"] > 100
        far.render(far=12.0, infinite=True, light="point", camera=far.camera)
        assert far.last["wrong"] == 0
        base = defaults(glass)
        for leak in ({"front_cap": False}, {"back_cap": False}, {"lost_edges": 48}):
            glass.render(**{**base, **leak})
            assert glass.last["leak"] > 0 and not glass.last["closed"], leak
        glass.render(**base)
        assert glass.last["leak"] == 0 and glass.last["closed"]
    finally:
        for f in (inside, far, glass):
            f.close()


def test_the_shadow_counts_mean_shadow_a_ray_to_the_light_hits_a_caster(tech):
    """Independent of any rasteriser: at sampled floor and wall pixels, stencil != 0 exactly where the ray from the
    seen point towards the sun crosses a caster (glfx.beyond.ray_hits, Moller-Trumbore in numpy)."""
    sc, light = tech.scene, B.light_at()
    fr = volumes.draw_frame(tech.renderer, tech.drawer, sc.everything, B.casters_of(sc), sc.camera, light)
    counts = tech.renderer.target.read_stencil()
    surf = shadowmaps.visible_surfaces(sc.everything, fr.camera, SIZE)
    ys, xs = np.nonzero(surf.covered & ~surf.unsure)
    pick = np.random.default_rng(7).choice(len(ys), 150, replace=False)
    towards = np.asarray(light.vector[:3])
    bad = []
    for y, x in zip(ys[pick], xs[pick]):
        p = surf.world[y, x] + 1e-4 * surf.normal[y, x]
        if surf.normal[y, x] @ towards <= 0.05:
            continue                                  # facing away: in its own volume, and unlit anyway
        hit = any(B.ray_hits(o, p, towards) for o in B.casters_of(sc))
        if hit != (counts[y, x] != 0):
            bad.append((y, x, hit, int(counts[y, x])))
    assert len(bad) <= 3, f"stencil and ray casting disagree at {bad[:5]}"


def test_the_table_of_what_each_technique_can_shadow():
    rows = B.can_shadow_rows()
    assert rows[0][0] == "technique" and [r[0] for r in rows[1:]] == list(B.TECHNIQUES)
    assert rows[1][2] == "no" and rows[2][2] == "yes" and rows[3][3].startswith("yes")


def test_light_and_figures_refuse_bad_values():
    with pytest.raises(ValueError, match="directional, point"):
        B.light_at("spot")
    with pytest.raises(ValueError, match="no shadow map figure control"):
        B.MapFigure(SIZE, show=["zoom"])


@pytest.mark.parametrize("name", list(FIGURES))
def test_the_main_control_changes_the_frame_over_its_whole_range(name):
    """tests/test_controls.py's criterion for every chapter figure: 90 % of 49 steps of the main control move it."""
    from test_controls import needed, sweep, verdict

    fig = {"CompareFigure": lambda: B.CompareFigure((3 * 96 + 8, 96))}.get(name, lambda: getattr(B, name)((96, 96)))()
    try:
        main, values, flags = sweep(fig)
        assert sum(flags) >= needed(len(flags)), verdict(main, values, flags)
    finally:
        fig.close()


def test_a_lamp_shadows_only_what_lies_between_it_and_the_caster():
    sc = B.chapter_scene()
    sphere = next(o for o in sc.objects if o.name == "sphere")
    c = sphere.model[:3, 3]
    lamp = scene.Light.point(c + np.array([0.0, 3.0, 0.0]))
    assert B.volumes_holding(c - np.array([0.0, 1.0, 0.0]), [sphere], lamp) == ["sphere"], "below it: in its shadow"
    assert B.volumes_holding(c + np.array([0.0, 1.5, 0.0]), [sphere], lamp) == [], "between it and the lamp: lit"
    assert B.volumes_holding(c + np.array([0.0, 4.0, 0.0]), [sphere], lamp) == [], "beyond the lamp: lit"


# ---------------------------------------------------------------------------------------------------------------
# The figures' frames in parts are the frames the whole passes draw
# ---------------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind,settings", [
    ("directional", volumes.Settings(method="zpass")),
    ("point", volumes.Settings(method="zfail")),
    ("point", volumes.Settings(method="zfail", far=11.0, infinite=False)),
    ("point", volumes.Settings(method="zfail", front_cap=False, lost_edges=6)),
    ("directional", volumes.Settings(method="zpass", two_sided=True, wrap=True)),
])
def test_the_parts_frame_is_the_lit_pass_with_the_stencil_test(kind, settings):
    """VolumeParts composes the lit picture where the stencil is 0 on the CPU; volumes.draw_frame draws the lit pass
    with glStencilFunc(GL_EQUAL, 0) on the GPU. They must be the same pixels (and the same counts)."""
    r = scene.Renderer(SIZE, samples=0)
    drawer = volumes.VolumeDrawer(r)
    sc = B.chapter_scene()
    parts = B.VolumeParts(r, drawer, sc)
    try:
        for light in (B.light_at(kind), B.light_at(kind, 200.0, 30.0)):
            cam = volumes.volume_camera(sc.camera, None if settings.infinite else settings.far)
            img, stencil = parts.frame(cam, light, settings)
            volumes.draw_frame(r, drawer, sc.everything, B.casters_of(sc), sc.camera, light, settings)
            gpu_img, gpu_stencil = r.read(), r.target.read_stencil()
            assert np.array_equal(stencil, gpu_stencil)
            assert (stencil != 0).any() and (stencil == 0).any()
            diff = np.abs(img.astype(np.int16) - gpu_img).max(axis=-1)
            assert (diff > 2).mean() < 0.0005, f"{(diff > 2).sum()} pixels differ from the GPU's lit pass"
    finally:
        parts.close()
        drawer.close()
        r.close()


def test_the_map_parts_frame_is_the_whole_shadow_mapped_frame():
    r = scene.Renderer(SIZE, samples=0)
    sc = B.chapter_scene()
    parts = B.MapParts(r, sc)
    smap = shadowmaps.ShadowMap(256)
    try:
        light = B.light_at("directional")
        for s in (shadowmaps.Settings(resolution=256), shadowmaps.Settings(resolution=256, pcf=3, slope=1.0),
                  shadowmaps.Settings(resolution=512)):
            parts.frame(sc.camera, light, s)
            img = r.read()
            shadowmaps.draw_frame(r, smap, sc.everything, sc.everything, sc.camera, light, s,
                                  view=parts.view(light))
            assert np.array_equal(img, r.read())
    finally:
        parts.close()
        smap.close()
        r.close()
