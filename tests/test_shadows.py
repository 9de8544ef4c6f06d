"""glfx.shadows: the slide's projection matrix, its w, and the shadow pass checked pixel by pixel against the CPU."""
import matplotlib.path as mpath
import numpy as np
import pytest

from glfx import meshes, scene, shadows as S, transforms as T

SIZE = (128, 128)
FLOOR_PLANE = np.array([0.0, 1.0, 0.0, 0.0])
SUN = scene.Light.directional((0.5, 1.0, 0.3))      # GL_POSITION w = 0: towards the sun, up
LAMP = scene.Light.point((1.0, 3.0, 0.8))


def random_plane(rng):
    n = rng.normal(size=3)
    return np.r_[n, rng.normal()] * rng.uniform(0.5, 3.0)


def h(plane, p):
    return p @ plane[:3] + plane[3]


# ---------------------------------------------------------------------------------------------------------------
# The matrix, on the CPU
# ---------------------------------------------------------------------------------------------------------------
def test_directional_light_gives_the_slide_matrix(rng):
    for _ in range(50):
        plane, d = random_plane(rng), rng.normal(size=3)
        a, b, c, dd = plane
        dx, dy, dz = d
        P = np.array([[b * dy + c * dz, -b * dx, -c * dx, -dd * dx],
                      [-a * dy, a * dx + c * dz, -c * dy, -dd * dy],
                      [-a * dz, -b * dz, a * dx + b * dy, -dd * dz],
                      [0, 0, 0, a * dx + b * dy + c * dz]])
        np.testing.assert_allclose(S.slide_matrix(plane, d), P, atol=1e-12)
        L = np.r_[-d, 0.0]                          # the slide's rays travel along D = -L
        M = S.shadow_matrix(plane, L)
        nd = plane[:3] @ d
        dinoshade = (plane @ L) * np.eye(4) - np.outer(L, plane)
        np.testing.assert_allclose(S.raw_shadow_matrix(plane, L), dinoshade, atol=1e-12)
        np.testing.assert_array_equal(S.raw_shadow_matrix(plane, L), -P)    # P(D) = -dinoshade(L), bit for bit
        # dinoshade's matrix when the sun is in front (n.L > 0, the slide's own w = n.D < 0), else negated
        np.testing.assert_allclose(M, np.sign(plane @ L) * dinoshade, atol=1e-12)
        if nd > 0:
            np.testing.assert_array_equal(M, S.slide_matrix(plane, d))


def test_floor_and_falling_sunlight():
    """y = 0 lit by rays going down: the slide's P has w = n.D = -1 < 0; dinoshade's matrix, w = n.L = +1."""
    P = S.slide_matrix(FLOOR_PLANE, (0.3, -1.0, 0.2))
    assert P[3, 3] == -1.0
    M = S.shadow_matrix(FLOOR_PLANE, (-0.3, 1.0, -0.2, 0.0))       # the sun up there: L = -D
    np.testing.assert_array_equal(M, -P)
    np.testing.assert_array_equal(M, S.raw_shadow_matrix(FLOOR_PLANE, (-0.3, 1.0, -0.2, 0.0)))
    p, w = S.transform_with_w([[1.0, 2.0, 3.0]], M)
    np.testing.assert_allclose(p, [[1.6, 0.0, 3.4]])
    assert w[0] == 1.0


@pytest.mark.parametrize("kind", ["point", "directional"])
def test_projected_points_land_on_the_plane_along_the_ray(rng, kind):
    for _ in range(40):
        plane = random_plane(rng)
        nn = plane[:3] / np.linalg.norm(plane[:3])
        foot = -plane[3] * plane[:3] / (plane[:3] @ plane[:3])     # a point of the plane
        side = rng.choice([-1.0, 1.0])                              # the light in front of or behind the plane
        rnd = rng.normal(size=(30, 3)) * 2
        if kind == "point":
            lpos = foot + rng.normal(size=3) + side * rng.uniform(2, 5) * nn
            light = np.r_[lpos, 1.0]
            ground = foot + rnd - (rnd @ nn)[:, None] * nn                   # points of the plane
            t = rng.uniform(0.05, 0.95, size=(30, 1))
            pts = lpos + t * (ground - lpos)                                 # between the light and the plane
        else:
            d = rng.normal(size=3)
            d = d - (d @ nn) * nn - side * rng.uniform(0.3, 2.0) * nn         # rays reaching the plane from `side`
            light = np.r_[-d, 0.0]                                            # towards the sun
            pts = foot + rnd
            pts += (side * (np.abs(pts - foot) @ np.abs(nn) + 0.1) - (pts - foot) @ nn)[:, None] * nn
        M = S.shadow_matrix(plane, light)
        proj, w = S.transform_with_w(pts, M)
        assert np.all(w > 0), "w must stay positive for points on the lit side"
        np.testing.assert_allclose(h(plane, proj), 0, atol=1e-9)                  # on the plane
        ray = light[:3] - pts if kind == "point" else np.broadcast_to(-light[:3], pts.shape)
        along = proj - pts
        np.testing.assert_allclose(np.cross(along, ray), 0, atol=1e-8)            # along the light's ray
        np.testing.assert_allclose(proj, S.ray_hits(pts, plane, light), atol=1e-9)  # S + alpha D, solved directly
        assert np.all(S.lit(pts, plane, light))
        assert S.light_side(plane, light) == side


def test_w_of_the_raw_formula_and_points_beyond_the_light():
    raw = S.raw_shadow_matrix(FLOOR_PLANE, (0.0, 1.0, 0.0, 0.0))
    assert S.transform_with_w([[0, 1, 0]], raw)[1][0] > 0, "dinoshade's (n.L) I - L n^T has w = n.L > 0 under the sun"
    assert S.transform_with_w([[0, 1, 0]], S.slide_matrix(FLOOR_PLANE, (0, -1, 0)))[1][0] < 0, "the slide's w = n.D < 0"
    # fix_w off: the slide's P for a sun (w = n.D < 0 on the lit side), dinoshade's unscaled one for a lamp
    np.testing.assert_array_equal(S.unscaled_matrix(FLOOR_PLANE, SUN), S.slide_matrix(FLOOR_PLANE, -np.array(SUN.vector[:3])))
    np.testing.assert_array_equal(S.unscaled_matrix(FLOOR_PLANE, LAMP), S.raw_shadow_matrix(FLOOR_PLANE, LAMP))
    under = S.raw_shadow_matrix(FLOOR_PLANE, (0.0, -1.0, 0.0, 0.0))
    assert S.transform_with_w([[0, 1, 0]], under)[1][0] < 0, "a sun below the floor: raw w < 0 above the floor"
    M = S.shadow_matrix(FLOOR_PLANE, LAMP)
    _, w = S.transform_with_w([[0, 1, 0], [0, 2.9, 0], [0, 4, 0]], M)
    assert w[0] > 0 and w[1] > 0 and w[2] < 0, "points above a point light are not on its lit side"
    # a light behind the plane: the matrix is scaled the other way, still w > 0 for points between it and the plane
    below = S.shadow_matrix(FLOOR_PLANE, (0, -3, 0, 1))
    assert S.transform_with_w([[0, -1, 0]], below)[1][0] > 0
    assert S.light_side(FLOOR_PLANE, (0, -3, 0, 1)) == -1 and S.light_side(FLOOR_PLANE, SUN) == 1


@pytest.mark.parametrize("plane, light, match", [
    (FLOOR_PLANE, (1.0, 0.0, 0.5, 0.0), "parallel"),
    ((0, 0, 0, 1), (0, -1, 0, 0), "zero"),
    (FLOOR_PLANE, (2.0, 0.0, 1.0, 1.0), "lies on the plane"),
    ((0, 1, 0, -2), (5.0, 2.0, -1.0, 1.0), "lies on the plane"),
    ((0, np.nan, 0, 0), (0, -1, 0, 0), "NaN"),
    (FLOOR_PLANE, (0, np.nan, 0, 0), "NaN"),
    (FLOOR_PLANE, (0, np.inf, 0, 1), "finite"),
    (FLOOR_PLANE, (0, 0, 0, 0), "non-zero direction"),
    ((0, 1, 0), (0, -1, 0, 0), "4 numbers"),
    (FLOOR_PLANE, (0, -1, 0), "4 numbers"),
    ("floor", (0, -1, 0, 0), "4 numbers"),
])
def test_bad_input_is_refused_clearly(plane, light, match):
    with pytest.raises(ValueError, match=match):
        S.shadow_matrix(plane, light)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="opaque, translucent"):
        S.Switches(style="soft")
    with pytest.raises(ValueError, match="none, raise, offset"):
        S.Switches(zfight="pray")
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        S.Switches(darkness=1.5)
    with pytest.raises(ValueError, match="factor, units"):
        S.Switches(offset=(1.0, np.nan))


def test_rasterizer_fills_each_pixel_centre_once():
    # a 10 x 6 pixel rectangle split along its diagonal: every centre counted exactly once
    quad = np.array([[[2, 3], [12, 3], [12, 9]], [[2, 3], [12, 9], [2, 9]]], float)
    c = S.rasterize(quad, (16, 16), count=True)
    assert c.max() == 1 and c.sum() == 60 and c[3:9, 2:12].all()
    # random triangles against matplotlib's point-in-polygon
    rng = np.random.default_rng(7)
    tri = rng.uniform(-5, 45, size=(20, 3, 2))
    yy, xx = np.mgrid[0:40, 0:40]
    centres = np.c_[xx.ravel() + 0.5, yy.ravel() + 0.5]
    want = np.zeros(1600, int)
    for t in tri:
        want += mpath.Path(t).contains_points(centres)
    got = S.rasterize(tri, (40, 40), count=True).ravel()
    assert np.abs(got - want).sum() <= 3, "only centres lying on an edge may differ"


# ---------------------------------------------------------------------------------------------------------------
# The shadow pass, on the GPU
# ---------------------------------------------------------------------------------------------------------------
def _scene():
    floor = scene.Object(meshes.floor(3.0), material=scene.Material((0.9, 0.9, 0.9, 1.0), specular=0.0), name="floor")
    objs = [
        scene.Object(meshes.sphere(0.4, 16, 32), T.translate(-0.3, 0.9, 0.1), scene.Material((0.8, 0.3, 0.2, 1))),
        scene.Object(meshes.torus(0.4, 0.12, 32, 16), T.translate(0.5, 0.6, -0.2) @ T.rotate(50, (1, 0, 0)),
                     scene.Material((0.2, 0.5, 0.9, 1))),
    ]
    cam = scene.Camera.orbit(20, 55, 5.5, (0.0, 0.0, 0.0))
    return floor, objs, cam


@pytest.fixture(scope="module")
def setup():
    return scene.Renderer(SIZE), *_scene()


def _shadow_pixels(setup, light, settings, **kw):
    r, floor, objs, cam = setup
    img = S.render_frame(r, floor, objs, cam, light, settings, draw_objects=False, **kw)
    ref = S.render_frame(r, floor, objs, cam, light, settings.but(shadows=False), draw_objects=False, **kw)
    return img, ref, S.darkened(img, ref)


@pytest.mark.parametrize("light", [SUN, LAMP], ids=["directional", "point"])
def test_gpu_shadow_matches_the_cpu_silhouette(setup, light):
    r, floor, objs, cam = setup
    st = S.Switches()
    _, _, got = _shadow_pixels(setup, light, st)
    want = S.predict_footprint(objs, FLOOR_PLANE, light, cam, SIZE, st) & S.predict_coverage([floor], cam, SIZE)
    assert want.sum() > 300, "the test scene must cast a sizeable shadow"
    # tolerance: IoU >= 0.98 and at most 12 pixels differ (pixel centres within rounding of an edge)
    assert S.iou(got, want) >= 0.98 and np.sum(got ^ want) <= 12, (S.iou(got, want), np.sum(got ^ want))


def test_stencil_keeps_shadows_on_the_floor_and_darkens_once(setup):
    r, floor, objs, cam = setup
    grazing = scene.Light.directional((-1.0, 0.6, 0.3))   # long, overlapping shadows that run past the floor
    on_floor = S.predict_coverage([floor], cam, SIZE)
    once = S.Switches(darkness=0.5)
    # without the stencil: spill past the floor, and pixels darkened twice where projected triangles overlap
    img, ref, dk = _shadow_pixels(setup, grazing, once.but(stencil=False, stencil_once=False))
    assert np.sum(dk & ~on_floor) > 50, "the artefact (spill) must show, or the fix proves nothing"
    ratio = img[..., :3].astype(float) / np.maximum(ref[..., :3], 1)
    assert np.sum(dk & np.all(ratio < 0.35, axis=-1)) > 100, "double blending must show without the stencil"
    # with the stencil: no shadow pixel off the floor, and each one is floor * (1 - darkness), once
    img, ref, dk = _shadow_pixels(setup, grazing, once)
    assert np.sum(dk & ~on_floor) == 0
    expect = ref[..., :3].astype(float) * 0.5
    assert np.all(np.abs(img[..., :3][dk] - expect[dk]) <= 2), "a shadow pixel was darkened more than once"
    pred = S.predict_footprint(objs, FLOOR_PLANE, grazing, cam, SIZE, once) & on_floor
    assert S.iou(dk, pred) >= 0.98
    # the stencil itself: floor pixels 1, shadowed floor pixels 2 (INCR once), nothing else
    S.draw_frame(r, floor, objs, cam, grazing, once, draw_objects=False)
    st = r.target.read_stencil()
    assert set(np.unique(st)) <= {0, 1, 2} and np.array_equal(st == 2, dk)


def test_unscaled_matrix_makes_the_shadow_vanish(setup):
    _, _, dk = _shadow_pixels(setup, SUN, S.Switches(fix_w=False))
    assert dk.sum() == 0, "w < 0 everywhere: the whole shadow is clipped"
    _, _, dk = _shadow_pixels(setup, SUN, S.Switches(fix_w=True))
    assert dk.sum() > 300


def test_light_behind_the_floor_casts_anti_shadows_unless_skipped(setup):
    below = scene.Light.point((0.3, -2.0, 0.2))
    _, _, dk = _shadow_pixels(setup, below, S.Switches(skip_behind=False))
    assert dk.sum() > 100, "the anti-shadow artefact must show"
    _, _, dk = _shadow_pixels(setup, below, S.Switches(skip_behind=True))
    assert dk.sum() == 0


def test_z_fighting_and_its_two_fixes(setup):
    r, floor, objs, cam = setup
    want = S.predict_footprint(objs, FLOOR_PLANE, SUN, cam, SIZE) & S.predict_coverage([floor], cam, SIZE)
    _, _, bare = _shadow_pixels(setup, SUN, S.Switches(zfight="none"))
    assert S.iou(bare, want) < 0.9, "without a fix the floor wins part of the depth test"
    for fix in (S.Switches(zfight="offset"), S.Switches(zfight="raise", lift=0.01)):
        _, _, dk = _shadow_pixels(setup, SUN, fix)
        pred = S.predict_footprint(objs, FLOOR_PLANE, SUN, cam, SIZE, fix) & S.predict_coverage([floor], cam, SIZE)
        assert S.iou(dk, pred) >= 0.98, fix.zfight


def test_blend_colours_of_opaque_and_translucent_shadows(setup):
    r, floor, objs, cam = setup
    for style, darkness in (("opaque", 0.7), ("translucent", 0.6)):
        glass = [scene.Object(o.mesh, o.model, scene.Material((*o.material.color[:3], 0.5))) for o in objs[:1]]
        st = S.Switches(style=style, darkness=darkness)
        img = S.render_frame(r, floor, glass, cam, SUN, st, draw_objects=False)
        ref = S.render_frame(r, floor, glass, cam, SUN, st.but(shadows=False), draw_objects=False)
        mask = S.predict_footprint(glass, FLOOR_PLANE, SUN, cam, SIZE)
        filt = S.shadow_filter(glass[0].material.color, darkness, style)
        expect = np.round(ref[..., :3][mask] * filt)
        assert np.abs(img[..., :3][mask] - expect).max() <= 2
        assert np.all(img[..., 3] == 255), "the shadow must leave the frame's alpha alone"
    assert not np.allclose(S.shadow_filter((0.8, 0.3, 0.2, 0.5), 0.6, "translucent"), 0.4), "tinted, not grey"


def test_draw_frame_logs_its_passes(setup):
    r, floor, objs, cam = setup
    info = S.draw_frame(r, floor, objs, cam, SUN)
    assert info["shadows"] and info["passes"] == ["floor -> stencil 1", "shadows", "objects"]
    np.testing.assert_allclose(info["plane"], FLOOR_PLANE)


def test_double_blending_where_the_cpu_counts_overlaps(setup):
    """Without the 'once' stencil, the pixels darkened twice are those the CPU sees covered by 2+ projected triangles."""
    r, floor, objs, cam = setup
    grazing = scene.Light.directional((-1.0, 0.6, 0.3))
    on_floor = S.predict_coverage([floor], cam, SIZE)
    for cull in (True, False):
        st = S.Switches(stencil_once=False, cull_back=cull)
        img, ref, dk = _shadow_pixels(setup, grazing, st)
        twice = dk & np.all(img[..., :3] < ref[..., :3] * 0.5 - 3, axis=-1)
        count = S.predict_footprint(objs, FLOOR_PLANE, grazing, cam, SIZE, st, count=True)
        assert S.iou(twice, (count >= 2) & on_floor) >= 0.95
        assert S.iou(dk, (count >= 1) & on_floor) >= 0.98, "culling the back half keeps the same silhouette"
        n_twice = int(twice.sum())
        if cull:
            assert 0 < n_twice < 0.9 * dk.sum(), "with culling, only real overlaps are blended twice"
        else:
            assert n_twice >= 0.98 * dk.sum(), "front and back faces both project: every pixel twice"
