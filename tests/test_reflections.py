"""glfx.reflections: the mirror matrix (numpy) and the mirror pass on the GPU, each trick against its artefact."""
import numpy as np
import pytest

from glfx import meshes, reflections as R, scene, transforms as T

BG = (0.0, 0.0, 0.0, 1.0)
SIZE = (96, 96)
FLAT = scene.RenderState(lighting=False, cull="BACK")


def _random_plane(rng):
    n = rng.normal(size=3) * rng.uniform(0.1, 5.0)   # deliberately not normalised
    return np.r_[n, rng.uniform(-3, 3)]


def _points_on(plane, rng, k=20):
    n, d = plane[:3], plane[3]
    p0 = -d * n / (n @ n)
    u = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
    v = np.cross(n, u)
    a, b = rng.uniform(-4, 4, (2, k))
    return p0 + a[:, None] * u + b[:, None] * v


def _pixels(camera, size, pts):
    """Independent projection: pixel (x right, y down) of world points, with the foundation's camera matrices."""
    w, h = size
    clip = camera.projection(w / h) @ camera.view() @ np.c_[pts, np.ones(len(pts))].T
    ndc = clip[:3] / clip[3]
    return np.c_[(ndc[0] + 1) * w / 2, (1 - ndc[1]) * h / 2]


def _unproject(camera, size, depth):
    """World positions of the pixels of a depth image (0..1), NaN where depth is the clear value."""
    h, w = depth.shape
    xs, ys = np.meshgrid((np.arange(w) + 0.5) / w * 2 - 1, 1 - (np.arange(h) + 0.5) / h * 2)
    ndc = np.stack([xs, ys, depth.astype(np.float64) * 2 - 1, np.ones_like(xs)], -1).reshape(-1, 4)
    inv = np.linalg.inv(camera.projection(w / h) @ camera.view())
    p = ndc @ inv.T
    p = (p[:, :3] / p[:, 3:]).reshape(h, w, 3)
    p[depth >= 1.0] = np.nan
    return p


def _drawn(img, bg=BG):
    return np.any(img[..., :3] != np.round(np.array(bg[:3]) * 255).astype(np.uint8), axis=-1)


# ---------------------------------------------------------------------------------------------------------------
# The matrix
# ---------------------------------------------------------------------------------------------------------------
def test_horizontal_mirror_is_glScalef():
    for plane in [(0, 1, 0, 0), (0, 2.5, 0, 0), (0, -1, 0, 0)]:
        assert np.allclose(R.reflection_matrix(plane), T.scale(1, -1, 1), atol=1e-15)
    # y = 1 (0, 1, 0, -1): scale about y = 1 = translate(0, 1, 0) scale(1, -1, 1) translate(0, -1, 0)
    expected = T.translate(0, 1, 0) @ T.scale(1, -1, 1) @ T.translate(0, -1, 0)
    assert np.allclose(R.reflection_matrix((0, 1, 0, -1)), expected, atol=1e-15)


def test_reflection_is_an_involution_with_det_minus_one_fixing_the_plane(rng):
    for _ in range(200):
        plane = _random_plane(rng)
        m = R.reflection_matrix(plane)
        assert np.allclose(m @ m, np.eye(4), atol=1e-12)
        assert np.isclose(np.linalg.det(m), -1.0, atol=1e-12)
        assert np.allclose(m[3], [0, 0, 0, 1])
        on = _points_on(plane, rng)
        assert np.allclose(T.apply(m, on), on, atol=1e-9)
        # any point: the segment to its image is along the normal and its midpoint lies on the plane
        p = rng.uniform(-5, 5, (20, 3))
        q = T.apply(m, p)
        n = plane[:3] / np.linalg.norm(plane[:3])
        assert np.allclose(np.cross(q - p, n), 0, atol=1e-9)
        assert np.allclose(((p + q) / 2) @ plane[:3] + plane[3], 0, atol=1e-9)
        # same plane at any scale (even a negative one): same mirror
        assert np.allclose(R.reflection_matrix(-3.7 * plane), m, atol=1e-12)
        assert R.front_face_for(m) == "CW" and R.front_face_for(m @ m) == "CCW"


@pytest.mark.parametrize("plane, words", [
    ((0, 0, 0, 1), "zero vector"),
    ((0, np.nan, 0, 0), "finite"),
    ((0, 1, 0, np.inf), "finite"),
    ((0, 1, 0), "4 numbers"),
    ([[0, 1, 0, 0]], "4 numbers"),
])
def test_bad_planes_are_refused_clearly(plane, words):
    with pytest.raises(ValueError, match=words):
        R.reflection_matrix(plane)


def test_bad_tricks_are_refused():
    with pytest.raises(ValueError, match="reflectivity"):
        R.Switches(reflectivity=1.5)
    with pytest.raises(ValueError, match="reflectivity"):
        R.Switches(reflectivity=float("nan"))
    with pytest.raises(ValueError, match="depth"):
        R.draw_facing_mirrors(scene.Renderer((16, 16)), [], R.facing_mirrors(), scene.Camera(), [], depth=99)
    with pytest.raises(ValueError, match="singular"):
        R.front_face_for(np.diag([1, 0, 1, 1.0]))


def test_path_length_is_eye_to_mirror_to_object(rng):
    for _ in range(50):
        plane = _random_plane(rng)
        n, d = plane[:3], plane[3]
        side = lambda x: x @ n + d  # noqa: E731
        eye, obj = rng.uniform(-4, 4, (2, 3))
        eye, obj = eye + (1 - side(eye)) * n / (n @ n), obj + (0.5 - side(obj)) * n / (n @ n)  # both in front
        img = R.mirror_points(plane, obj[None])[0]
        t = side(eye) / (side(eye) - side(img))      # where the eye -> image segment meets the mirror
        x = eye + t * (img - eye)
        assert abs(side(x)) < 1e-9
        expected = np.linalg.norm(x - eye) + np.linalg.norm(obj - x)
        assert np.isclose(R.path_length(eye, plane, obj[None])[0], expected, rtol=1e-10)


def test_mirror_of_a_flat_object_has_its_plane():
    floor = scene.Object(meshes.floor(2.0), T.translate(0, 0.3, 0))
    assert np.allclose(R.Mirror.of(floor).plane, (0, 1, 0, -0.3))
    m = R.standing_mirror(tilt=30)
    n = np.array(m.plane[:3])
    assert np.isclose(n @ [0, 0, 1], np.cos(np.radians(30))) and n[1] > 0  # leaning back: looks a little up
    assert np.isclose(m.plane[3], 1.4 * n[2])                              # passes through (0, 0, -1.4)


# ---------------------------------------------------------------------------------------------------------------
# On the GPU
# ---------------------------------------------------------------------------------------------------------------
CAM = scene.Camera(eye=(1.5, 2.2, 4.0), target=(0, -0.3, 0), fovy=50)


@pytest.mark.parametrize("plane", [(0, 1, 0, 0), (0.3, 1.0, -0.4, 0.2), (0, 0.5, 1.0, 1.6)])
def test_reflection_lands_where_the_mirrored_vertices_project(plane):
    """Tolerance: the silhouette's bounding box within 1 px of the projected mirrored cube corners' box."""
    r = scene.Renderer(SIZE)
    model = T.translate(0.2, 0.9, 0.1) @ T.rotate(25, (1, 1, 0))
    cube = scene.Object(meshes.cube(0.6), model)
    corners = T.apply(model, np.array([[x, y, z] for x in (-.3, .3) for y in (-.3, .3) for z in (-.3, .3)]))
    pl = np.array(plane) / np.linalg.norm(plane[:3])
    assert np.all(corners @ pl[:3] + pl[3] > 0), "the test cube must stand in front of the mirror"
    n, d = np.array(plane[:3], float), float(plane[3])
    mirrored = corners - 2 * ((corners @ n + d) / (n @ n))[:, None] * n   # independent of the code under test
    r.clear(BG)
    mirror = R.Mirror([scene.Object(meshes.quad(20, 20))], plane)
    R.draw_reflection(r, [cube], mirror, CAM, [], R.Switches(stencil=False), state=FLAT)
    mask = _drawn(r.read())
    assert mask.sum() > 50
    ys, xs = np.nonzero(mask)
    px = _pixels(CAM, SIZE, mirrored)
    assert np.all(px >= 0) and np.all(px <= SIZE[0]), "the mirrored cube must be fully in view"
    got = np.array([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1], float)   # pixel edges
    want = np.array([px[:, 0].min(), px[:, 1].min(), px[:, 0].max(), px[:, 1].max()])
    assert np.all(np.abs(got - want) <= 1.0), (got, want)


def test_eye_in_the_mirror_plane_sees_a_symmetric_image():
    """Eye on y = 0 looking along it: the reflection (culling flipped, lights mirrored) is the real image flipped
    top to bottom; with the lights left unmirrored it is not. Tolerance: 3/255 on 99 % of the object's pixels."""
    size = (96, 96)
    r = scene.Renderer(size)
    cam = scene.Camera(eye=(0.3, 0.0, 4.0), target=(0.0, 0.0, 0.0), fovy=50)
    objs = [scene.Object(meshes.torus(0.5, 0.2, 32, 16), T.translate(0.1, 0.9, 0) @ T.rotate(50, (1, 0.3, 0)),
                         scene.Material((0.9, 0.6, 0.2, 1), specular=0.6))]
    light = [scene.Light.point((1.5, 2.5, 2.0))]
    mirror = R.Mirror([scene.Object(meshes.floor(10))], (0, 1, 0, 0))
    r.render(objs, cam, light, background=BG, state=scene.RenderState(cull="BACK"))
    real = r.read().astype(int)

    def reflected(**tricks):
        r.clear(BG)
        R.draw_reflection(r, objs, mirror, cam, light, R.Switches(stencil=False, **tricks),
                          state=scene.RenderState(cull="BACK"))
        return r.read().astype(int)

    good, unlit = reflected(), reflected(mirror_lights=False)
    flipped = real[::-1]
    obj = _drawn(flipped.astype(np.uint8)) | _drawn(good.astype(np.uint8))
    assert obj.sum() > 200
    err = np.abs(good - flipped)[..., :3].max(-1)[obj]
    assert np.mean(err <= 3) >= 0.99, np.mean(err <= 3)
    err_unlit = np.abs(unlit - flipped)[..., :3].max(-1)[obj]
    assert np.mean(err_unlit > 10) > 0.2, "lights left unmirrored must light the reflection from the wrong side"


def test_unflipped_culling_loses_the_front_faces():
    """BACK culling through the mirror without glFrontFace(GL_CW): the nearest faces vanish, the inside shows."""
    r = scene.Renderer(SIZE)
    cube = scene.Object(meshes.cube(0.7), T.translate(0, 0.7, 0) @ T.rotate(30, (1, 1, 0)))
    mirror = R.Mirror([scene.Object(meshes.floor(10))], (0, 1, 0, 0))

    def depth(flip, cull):
        r.clear(BG)
        R.draw_reflection(r, [cube], mirror, CAM, [], R.Switches(stencil=False, flip_culling=flip),
                          state=FLAT.but(cull=cull))
        return r.target.read_depth(), _drawn(r.read())

    nearest, m0 = depth(True, None)        # no culling: the depth test alone keeps the nearest faces
    flipped, m1 = depth(True, "BACK")
    unflipped, m2 = depth(False, "BACK")
    assert m0.sum() > 100 and np.array_equal(m0, m1)
    assert np.allclose(flipped[m0], nearest[m0], atol=1e-6), "flipped culling keeps exactly the front faces"
    behind = unflipped[m0] > nearest[m0] + 1e-5
    assert behind.mean() > 0.95, f"only {behind.mean():.0%} of the pixels show the far faces"


def _footprint(camera, size, obj, grow=1.0):
    """Pixels within grow px of a flat 4-vertex mirror's projected outline (a convex quad), from numpy."""
    px = _pixels(camera, size, T.apply(obj.model, obj.mesh.positions.astype(float)))
    c = px.mean(0)
    px = px[np.argsort(np.arctan2(px[:, 1] - c[1], px[:, 0] - c[0]))]   # around the centre
    ys, xs = np.mgrid[0:size[1], 0:size[0]] + 0.5
    inside = np.ones((size[1], size[0]), bool)
    for i in range(4):
        a, b = px[i], px[(i + 1) % 4]
        e = b - a
        side = (e[0] * (c[1] - a[1]) - e[1] * (c[0] - a[0]))          # the centre's side of this edge
        dist = np.sign(side) * (e[0] * (ys - a[1]) - e[1] * (xs - a[0])) / np.linalg.norm(e)
        inside &= dist >= -grow
    return inside


@pytest.mark.parametrize("kind", ["floor", "tilted"])
def test_no_reflected_pixel_outside_the_mirror_with_the_stencil(kind):
    size = (128, 128)
    r = scene.Renderer(size)
    if kind == "floor":
        sc = R.reflection_scene(floor_size=1.2)
        mirror, objects = R.Mirror.of(sc.floor), sc.everything
        cam = scene.Camera.orbit(-25, 24, 5.0, (0, 0.25, 0))
    else:
        sc = R.reflection_scene()
        mirror = R.standing_mirror(tilt=20, width=1.2, height=0.9)
        objects = [*sc.everything, *mirror.surface]
        cam = R.TILTED_CAMERA
    kw = dict(reflectivity=1.0, show_mirror=False, real=False, background=BG)
    spill = _drawn(R.draw_reflected_frame(r, objects, mirror, cam, sc.lights, stencil=False, **kw))
    held = _drawn(R.draw_reflected_frame(r, objects, mirror, cam, sc.lights, stencil=True, **kw))
    inside_grown = _footprint(cam, size, mirror.surface[0], grow=1.0)   # 1 px of tolerance at the edges
    assert held.sum() > 100, "some reflection must show inside the mirror"
    assert (spill & ~inside_grown).sum() > 100, "without the stencil the reflection must spill (else no test)"
    assert (held & ~inside_grown).sum() == 0, "a reflected pixel outside the mirror with the stencil on"
    assert np.array_equal(held, held & (r.target.read_stencil() == 1))


def test_the_between_hook_comes_after_the_mirror_and_before_the_objects():
    r = scene.Renderer((32, 32))
    sc = R.reflection_scene()
    seen = []
    R.draw_reflected_frame(r, sc.everything, R.Mirror.of(sc.floor), sc.camera, sc.lights,
                           between=lambda rd: seen.append(list(rd.log)), read=False)
    assert seen == [["1 mirror -> stencil (ALWAYS, REPLACE 1)",
                     "2 reflection through the mirror matrix (stencil EQUAL 1)",
                     "3 mirror blended (reflectivity 0.50)"]]
    assert r.log[-1] == "5 real objects"


def test_clipping_keeps_the_reflection_behind_the_mirror():
    """A sphere sinking into the floor: unclipped, its mirrored lower half pokes above y = 0 (tolerance 0.02)."""
    r = scene.Renderer(SIZE)
    ball = scene.Object(meshes.sphere(0.5, 16, 32), T.translate(0, 0.1, 0))   # 0.4 of it below the floor
    mirror = R.Mirror([scene.Object(meshes.floor(10))], (0, 1, 0, 0))

    def heights(clip):
        r.clear(BG)
        R.draw_reflection(r, [ball], mirror, CAM, [], R.Switches(stencil=False, clip=clip), state=FLAT)
        world = _unproject(CAM, SIZE, r.target.read_depth())
        return world[..., 1][np.isfinite(world[..., 1])]

    clipped, unclipped = heights(True), heights(False)
    assert clipped.size > 100 and clipped.max() <= 0.02
    assert unclipped.max() > 0.3, "without the clip plane the part that sank in must come out above the mirror"


def test_radial_fog_on_the_mirror_pass_is_fog_over_the_whole_path():
    """EXP fog with the radial coordinate on the mirror pass: f = exp(-density * (eye->mirror->object)).
    Pixels of a flat board mirrored in y = 0, predicted from the ray through each pixel centre; 2/255."""
    size = (64, 64)
    r = scene.Renderer(size)
    cam = scene.Camera(eye=(0.0, 1.5, 3.0), target=(0, -0.8, 0), fovy=50)
    h = 0.6
    board = scene.Object(meshes.floor(3.0, y=h), material=scene.Material((0.9, 0.5, 0.1, 1)))
    fog = scene.Fog("exp", (0.2, 0.4, 0.8, 1), density=0.35, coordinate="radial")
    mirror = R.Mirror([scene.Object(meshes.floor(10))], (0, 1, 0, 0))
    r.clear(BG)
    R.draw_reflection(r, [board], mirror, cam, [], R.Switches(stencil=False),
                      state=scene.RenderState(lighting=False, fog=fog))
    img = r.read()[..., :3].astype(float) / 255
    # CPU: the ray through each pixel centre meets the mirrored board (y = -h) at q; path = |q - eye|
    w, hh = size
    xs, ys = np.meshgrid((np.arange(w) + 0.5) / w * 2 - 1, 1 - (np.arange(hh) + 0.5) / hh * 2)
    inv = np.linalg.inv(cam.projection(1.0) @ cam.view())
    far = np.stack([xs, ys, np.ones_like(xs), np.ones_like(xs)], -1) @ inv.T
    far = far[..., :3] / far[..., 3:]
    eye = np.array(cam.eye)
    dirs = far - eye
    t = (-h - eye[1]) / dirs[..., 1]
    q = eye + t[..., None] * dirs
    inside = (t > 0) & (np.abs(q[..., 0]) < 1.4) & (np.abs(q[..., 2]) < 1.4)
    real_point = q * [1, -1, 1]
    path = np.linalg.norm(q - eye, axis=-1)
    assert np.allclose(path[inside], R.path_length(eye, (0, 1, 0, 0), real_point[inside]))
    f = np.exp(-0.35 * path)[..., None]
    want = f * np.array([0.9, 0.5, 0.1]) + (1 - f) * np.array([0.2, 0.4, 0.8])
    assert inside.sum() > 500
    err = np.abs(img - want).max(-1)[inside]
    assert err.max() <= 2.5 / 255, err.max() * 255
    # eye-plane fog on the same pass gives another answer: |z_eye| < radial distance off the view axis
    r.clear(BG)
    R.draw_reflection(r, [board], mirror, cam, [], R.Switches(stencil=False),
                      state=scene.RenderState(lighting=False,
                                              fog=scene.Fog("exp", fog.color, density=0.35, coordinate="eye")))
    eye_img = r.read()[..., :3].astype(float) / 255
    assert np.abs(eye_img - want).max(-1)[inside].max() > 4 / 255


def test_reflected_frame_follows_the_scenario_and_blends_by_reflectivity():
    r = scene.Renderer((64, 64))
    sc = R.reflection_scene()
    mirror = R.Mirror.of(sc.floor)
    opaque = R.draw_reflected_frame(r, sc.everything, mirror, sc.camera, sc.lights, reflectivity=0.0)
    assert r.log == ["1 mirror -> stencil (ALWAYS, REPLACE 1)",
                     "2 reflection through the mirror matrix (stencil EQUAL 1)",
                     "3 mirror blended (reflectivity 0.00)", "5 real objects"]
    plain = r.render(sc.everything, sc.camera, sc.lights, background=sc.background,
                     state=scene.RenderState(cull="BACK"))
    assert np.abs(opaque.astype(int) - plain.astype(int)).max() <= 1, "reflectivity 0 is a plain floor"
    # reflectivity r: floor pixels are (1 - r) floor + r reflection, as the blend equation says (2/255)
    refl_only = R.draw_reflected_frame(r, sc.everything, mirror, sc.camera, sc.lights, reflectivity=1.0, real=False)
    half = R.draw_reflected_frame(r, sc.everything, mirror, sc.camera, sc.lights, reflectivity=0.3, real=False)
    floor_only = R.draw_reflected_frame(r, sc.everything, mirror, sc.camera, sc.lights, reflectivity=0.0, real=False)
    on_floor = r.target.read_stencil() == 1
    want = 0.7 * floor_only[..., :3].astype(float) + 0.3 * refl_only[..., :3]
    assert np.abs(half[..., :3] - want)[on_floor].max() <= 2.0


def test_two_facing_mirrors_mark_one_stencil_value_per_level():
    r = scene.Renderer((96, 96))
    mirrors = R.facing_mirrors()
    sc = R.facing_scene()
    cam = R.FACING_CAMERA
    plain = r.render(sc.everything, cam, sc.lights, background=sc.background, state=scene.RenderState(cull="BACK"))
    frames = {}
    for depth in (0, 1, 3):
        frames[depth] = R.draw_facing_mirrors(r, sc.everything, mirrors, cam, sc.lights, depth=depth,
                                              background=sc.background)
        levels = set(np.unique(r.target.read_stencil()).tolist())
        if depth:
            assert levels == set(range(depth + 1)), levels
    assert not np.array_equal(frames[1], frames[3])
    st = r.target.read_stencil()
    assert (st >= 2).sum() > 20
    # where no mirror shows (stencil 0), the frame is the plain scene
    assert np.abs(frames[3].astype(int) - plain)[st == 0].max() <= 1
    # level 2 seen through mirror A is the scene through M_A M_B: a translation by twice the gap
    ma, mb = mirrors[0].matrix, mirrors[1].matrix
    assert np.allclose(ma @ mb, T.translate(0, 0, -2 * 2 * 1.6), atol=1e-12)
    assert np.any(frames[0] != plain)  # the mirrors themselves are drawn at depth 0


@pytest.mark.parametrize("tricks", [{}, {"flip_culling": False}, {"mirror_lights": False}, {"clip": False},
                                    {"stencil": False}, {"reflectivity": 0.9}])
def test_real_objects_first_gives_the_same_pixels(tricks):
    """Nothing behind the mirror can hide what stands before it: the faster order changes no pixel (1/255)."""
    r = scene.Renderer((64, 64))
    sc = R.reflection_scene(sink=0.3)
    mirror = R.Mirror.of(sc.floor)
    a = R.draw_reflected_frame(r, sc.everything, mirror, sc.camera, sc.lights, **tricks)
    b = R.draw_reflected_frame(r, sc.everything, mirror, sc.camera, sc.lights, order="objects first", **tricks)
    assert r.log[0] == "0 real objects first"
    assert np.abs(a.astype(int) - b).max() <= 1
    with pytest.raises(ValueError, match="order"):
        R.draw_reflected_frame(r, sc.everything, mirror, sc.camera, sc.lights, order="backwards")


# Camera under the floor / behind the mirror
# ------------------------------------------------------------------------------------------------------------
UNDER = np.round(np.array(scene.UNDERSIDE[:3]) * 255)


@pytest.mark.parametrize("tricks", [{}, {"stencil": False}, {"order": "objects first"}])
def test_from_under_the_floor_its_underside_hides_everything_above_it(tricks):
    """Eye at elevation -20: every floor pixel (1 px in from its numpy outline) is the flat underside colour.

    Today's bug would show the mirrored objects there (they lie under the floor, in front of the eye) or, with the
    floor culled, the background through it. The objects all stand above the floor, so none is in front of it."""
    size = (128, 128)
    r = scene.Renderer(size)
    sc = R.reflection_scene()
    below = scene.Camera.orbit(-25, -20, 5.0, (0, 0.25, 0))
    assert T.side_of((0, 1, 0, 0), below.eye) < 0
    img = R.draw_reflected_frame(r, sc.everything, R.Mirror.of(sc.floor), below, sc.lights, **tricks)
    inner = _footprint(below, size, sc.floor, grow=-1.0)
    assert inner.sum() > 2000, "the floor must fill a good part of the frame (else no test)"
    off = np.abs(img[inner][:, :3] - UNDER).max(-1) > 1
    assert off.sum() == 0, f"{off.sum()} floor pixels seen from below are not the underside colour {UNDER}"
    assert "2 reflection through the mirror matrix (stencil EQUAL 1)" not in r.log, "no mirror pass from behind"
    # the same camera above the floor does show the reflection there: the test can tell the two apart
    above = scene.Camera.orbit(-25, 20, 5.0, (0, 0.25, 0))
    img = R.draw_reflected_frame(r, sc.everything, R.Mirror.of(sc.floor), above, sc.lights, **tricks)
    inner = _footprint(above, size, sc.floor, grow=-1.0)
    assert (np.abs(img[inner][:, :3] - UNDER).max(-1) <= 1).sum() == 0


def test_behind_a_standing_mirror_its_back_is_opaque_and_nothing_is_reflected():
    size = (128, 128)
    r = scene.Renderer(size)
    sc = R.reflection_scene()
    mirror = R.standing_mirror(tilt=10)
    back = scene.Camera.orbit(180, 12, 5.2, (0, 0.6, -0.4))   # behind the mirror, which faces +z
    assert T.side_of(mirror.plane, back.eye) < 0
    img = R.draw_reflected_frame(r, [*sc.everything, *mirror.surface], mirror, back, sc.lights)
    inner = _footprint(back, size, mirror.surface[0], grow=-1.0)
    assert inner.sum() > 1500
    off = np.abs(img[inner][:, :3] - UNDER).max(-1) > 1
    assert off.sum() == 0, f"{off.sum()} pixels of the mirror's back are not the flat back colour"
    assert not any(label.startswith("2 reflection") for label in r.log)


def _surface_samples(obj, k=24):
    """Points all over an object's triangles (a k x k barycentric grid each), in world space."""
    tri = obj.mesh.positions[obj.mesh.indices].astype(np.float64)          # (T, 3, 3)
    u, v = np.meshgrid(np.linspace(0, 1, k), np.linspace(0, 1, k))
    keep = u + v <= 1
    u, v = u[keep], v[keep]
    pts = tri[:, None, 0] + u[None, :, None] * (tri[:, None, 1] - tri[:, None, 0]) \
        + v[None, :, None] * (tri[:, None, 2] - tri[:, None, 0])
    return T.apply(obj.model, pts.reshape(-1, 3))


@pytest.mark.parametrize("tilt", [-20.0, 0.0, 15.0])
def test_tilted_mirror_clip_toggle_changes_exactly_where_the_mirrored_buried_part_lands(tilt):
    """The cube goes through the standing mirror. Unclipped, the mirror image of its part behind the mirror comes
    out in front of the glass: the pixels the toggle changes (> 8/255) must lie where numpy projects that mirrored
    part (2 px of tolerance), and there must be enough of them to see."""
    size = (160, 160)
    fig = R.TiltedFigure(size)
    fig.renderer.target.set_samples(0)             # a pixel count against numpy: single-sample, not the shown frame
    a, b = fig.render(tilt=tilt), fig.render(tilt=tilt, clip=False)
    changed = np.abs(a[..., :3].astype(int) - b[..., :3]).max(-1) > 8
    mirror = R.standing_mirror(tilt)
    pts = _surface_samples(fig.scene.objects[1])
    behind = np.array([T.side_of(mirror.plane, p) < 0 for p in pts])
    assert 0.05 < behind.mean() < 0.95, "the cube must cross the mirror plane"
    px = np.floor(_pixels(R.TILTED_CAMERA, size, R.mirror_points(mirror.plane, pts[behind]))).astype(int)
    where = np.zeros(size[::-1], bool)
    ok = (px[:, 0] >= 0) & (px[:, 0] < size[0]) & (px[:, 1] >= 0) & (px[:, 1] < size[1])
    where[px[ok, 1], px[ok, 0]] = True
    for _ in range(2):                                                    # grow by 2 px
        grown = where.copy()
        grown[1:] |= where[:-1]; grown[:-1] |= where[1:]; grown[:, 1:] |= where[:, :-1]; grown[:, :-1] |= where[:, 1:]
        where = grown
    assert changed.sum() > 40, f"the clip toggle must change the picture at tilt {tilt} (only {changed.sum()} px)"
    assert (changed & ~where).sum() == 0, f"{(changed & ~where).sum()} changed pixels outside the mirrored part"
    fig.close()


def test_facing_mirrors_from_behind_one_and_from_under_the_floor():
    """Behind mirror B its back is opaque (every pixel of its numpy outline, 1 px in, is the flat back colour) and
    its chain of reflections is not drawn; under the floor, the floor's underside covers the room above it."""
    size = (128, 128)
    fig = R.FacingFigure(size)
    a, b = fig.mirrors
    behind_b = scene.Camera.orbit(20, 15, 4.5, (0, 0.6, 0), fovy=60)
    assert T.side_of(b.plane, behind_b.eye) < 0 < T.side_of(a.plane, behind_b.eye)
    img = fig.render(camera=behind_b)
    inner = _footprint(behind_b, size, b.surface[0], grow=-1.0)
    assert inner.sum() > 1500
    off = np.abs(img[inner][:, :3] - UNDER).max(-1) > 1
    assert off.sum() == 0, f"{off.sum()} pixels of mirror B's back show something else (the room behind it)"
    below = scene.Camera.orbit(20, -25, 3.0, (0, 0.6, 0), fovy=60)
    img = fig.render(camera=below)
    inner = _footprint(below, size, fig.scene.floor, grow=-1.0)
    under = np.abs(img[inner][:, :3] - UNDER).max(-1) <= 1
    assert inner.sum() > 1500 and under.mean() > 0.99, f"only {under.mean():.1%} of the floor shows its underside"
    fig.close()
