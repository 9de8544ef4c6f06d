"""Shadow volumes (chapter 07): the meshes' adjacency, the silhouette, the volume, and the GPU's stencil counts against
the numpy reference of every pass.

The oracle: glfx.volumes.stencil_reference rasterises the volumes at pixel centres (glfx.raster) and applies the
stencil ops face by face. Its counts must equal the GPU's on every pixel it calls decided, exactly; a pixel is
undecided only where a float32 GPU could round either way (a pixel centre within 1/64 pixel of an edge the surface
does not continue across, two depths within 2e-6), and those must stay rare (UNDECIDED). The depth pass's reference
agrees with the GPU's depth buffer to 1e-6 plus the triangle's depth slope over 1/128 pixel, on every decided pixel.
"""
import numpy as np
import pytest

from glfx import meshes, raster, scene, transforms as T, volumes

SIZE = (160, 120)
UNDECIDED = 0.02         # at most this share of the pixels left undecided by the reference
SUN = scene.Light.directional((0.6, 1.0, 0.4))
LAMP = scene.Light.point((1.0, 3.0, 1.5))


def small_scene():
    """The demo scene with lighter meshes (the reference rasterises every triangle on the CPU)."""
    sc = scene.demo_scene()
    lighter = {"sphere": meshes.sphere(0.5, 12, 24), "torus": meshes.torus(0.45, 0.16, 24, 12)}
    for o in sc.objects:
        o.mesh = lighter.get(o.name, o.mesh)
    return sc


@pytest.fixture(scope="module")
def world():
    r = scene.Renderer(SIZE)
    drawer = volumes.VolumeDrawer(r)
    yield r, drawer, small_scene()
    drawer.close()
    r.close()


def gpu_and_reference(world, light, settings, camera=None):
    r, drawer, sc = world
    fr = volumes.draw_frame(r, drawer, sc.everything, sc.objects, camera or sc.camera, light, settings)
    got = r.target.read_stencil()
    depth = volumes.depth_reference(sc.everything, fr.camera, SIZE)
    ref = volumes.stencil_reference(fr.volumes, fr.camera, SIZE, depth, settings)
    return got, ref, fr, depth


def assert_exact(got, ref, what):
    decided = ~ref.undecided
    wrong = (got != ref.stencil) & decided
    assert ref.undecided.mean() <= UNDECIDED, f"{what}: {ref.undecided.sum()} pixels undecided"
    assert not wrong.any(), (f"{what}: {wrong.sum()} decided pixels differ, e.g. at {np.argwhere(wrong)[:3].tolist()}: "
                             f"GPU {got[wrong][:3]}, numpy {ref.stencil[wrong][:3]}")


# ---------------------------------------------------------------------------------------------------------------
# Meshes and geometry
# ---------------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("mesh", [meshes.cube(0.8), meshes.sphere(0.5, 12, 24), meshes.sphere(0.5, 32, 64),
                                  meshes.torus(0.45, 0.16, 48, 24)], ids=["cube", "sphere", "fine sphere", "torus"])
def test_the_casters_are_closed_once_welded_with_the_right_euler_characteristic(mesh):
    tris = meshes.welded_triangles(mesh)
    assert meshes.is_closed(tris)
    corners, edges = len(np.unique(tris)), len(tris) * 3 // 2
    euler = corners - edges + len(tris)
    assert euler == (0 if mesh.name == "torus" else 2), f"{mesh.name}: V - E + F = {euler}"
    assert not meshes.is_closed(mesh.indices), f"{mesh.name} unwelded has seams (one vertex per face or per side)"


def test_an_open_or_miswound_surface_is_not_closed():
    assert not meshes.is_closed(meshes.welded_triangles(meshes.floor(2.0)))
    tris = meshes.welded_triangles(meshes.cube(1.0)).copy()
    tris[3] = tris[3][::-1]                      # one triangle wound the wrong way
    assert not meshes.is_closed(tris)
    with pytest.raises(ValueError, match="not closed"):
        volumes.adjacency(meshes.floor(2.0))


def _brute_silhouette(mesh, light):
    """The silhouette by a dictionary of edges (an independent implementation): edges whose two faces disagree."""
    weld = meshes.weld(mesh)
    tris = mesh.indices.astype(int)
    lit = volumes.facing_light(mesh.positions, tris, light)
    owner = {}
    for t, tri in enumerate(tris):
        for k in range(3):
            owner[(weld[tri[k]], weld[tri[(k + 1) % 3]])] = t
    found = set()
    for (a, b), t in owner.items():
        if lit[t] and not lit[owner[(b, a)]]:
            found.add((a, b))
    return found


@pytest.mark.parametrize("light", [SUN.vector, LAMP.vector, (0.0, 0.0, 3.0, 1.0)], ids=["sun", "lamp", "lamp ahead"])
def test_the_silhouette_is_where_facing_changes_and_forms_closed_loops(light):
    for mesh in (meshes.sphere(0.5, 12, 24), meshes.torus(0.45, 0.16, 24, 12), meshes.cube(1.0)):
        edges = volumes.silhouette(mesh, np.asarray(light))
        weld = meshes.weld(mesh)
        got = {(weld[a], weld[b]) for a, b in edges}
        assert got == _brute_silhouette(mesh, np.asarray(light)), mesh.name
        starts, ends = np.bincount(weld[edges[:, 0]], minlength=len(weld)), np.bincount(weld[edges[:, 1]],
                                                                                        minlength=len(weld))
        assert np.array_equal(starts, ends), f"{mesh.name}: the silhouette does not close into loops"


def test_a_spheres_silhouette_under_a_sun_lies_on_its_terminator():
    mesh = meshes.sphere(1.0, 24, 48)
    towards = np.array([0.3, 1.0, -0.2]) / np.linalg.norm([0.3, 1.0, -0.2])
    edges = volumes.silhouette(mesh, (*towards, 0.0))
    p = mesh.positions[edges.ravel()].astype(float)
    assert np.abs(p @ towards).max() < np.sin(np.pi / 24) + 1e-6, "silhouette corners far from the great circle"


def test_extruded_corners_lie_at_infinity_on_the_rays_from_the_light():
    pts = np.random.default_rng(3).normal(size=(20, 3))
    lamp = np.array([0.5, 4.0, -1.0, 1.0])
    far = volumes.extrude(pts, lamp)
    assert np.all(far[:, 3] == 0)
    ray = pts - lamp[:3]
    assert np.allclose(np.cross(far[:, :3], ray), 0) and np.all(np.einsum("ij,ij->i", far[:, :3], ray) > 0)
    sun = volumes.extrude(pts, (0.0, 1.0, 0.0, 0.0))
    assert np.allclose(sun, [0, -1, 0, 0]), "a sun sends every point to the one point (-L, 0)"


@pytest.mark.parametrize("light", [SUN, LAMP], ids=["sun", "lamp"])
def test_volumes_are_closed_and_leaky_ones_are_not(light):
    sc = small_scene()
    for obj in sc.objects:
        v = volumes.shadow_volume(obj, light.vector)
        assert v.is_closed(), obj.name
        assert np.all(v.corners[v.triangles(("back_cap",))][..., 3] == 0)
        assert np.all(v.corners[v.front_cap][..., 3] == 1)
        assert not v.is_closed(("sides", "back_cap")) or not len(v.front_cap), f"{obj.name} without its front cap"
        assert not volumes.shadow_volume(obj, light.vector, lost_edges=1).is_closed(), obj.name
    if light.vector[3]:
        assert not v.is_closed(("sides", "front_cap")), "a lamp's volume without its back cap leaks"
    else:
        assert len(v.back_cap) == 0, "a sun's back cap shrinks to a point: none is drawn"


def test_infinite_perspective_is_perspectives_limit_and_keeps_points_at_infinity():
    fin, inf = T.perspective(50, 1.5, 0.2, 1e9), T.infinite_perspective(50, 1.5, 0.2)
    assert np.allclose(fin, inf, atol=1e-8)
    eps = 2.0 ** -16
    c = T.infinite_perspective(50, 1.5, 0.2, eps) @ [0.3, -0.2, -1.0, 0.0]
    assert c[3] > 0 and np.isclose(c[2] / c[3], 1 - eps), "a point at infinity ahead lands just inside the far plane"
    c = T.perspective(50, 1.5, 0.2, 40.0) @ [0.3, -0.2, -1.0, 0.0]
    assert c[2] / c[3] > 1, "a finite far plane clips it"
    with pytest.raises(ValueError):
        T.infinite_perspective(50, 1.5, 0.0)


# ---------------------------------------------------------------------------------------------------------------
# The passes on the GPU against numpy
# ---------------------------------------------------------------------------------------------------------------
def test_the_depth_pass_matches_its_reference(world):
    r, drawer, sc = world
    volumes.draw_frame(r, drawer, sc.everything, sc.objects, sc.camera, SUN)
    got = r.target.read_depth()
    ref = volumes.depth_reference(sc.everything, volumes.volume_camera(sc.camera), SIZE).buffer
    ok = ~ref.unsure
    assert ok.mean() > 0.98
    assert np.array_equal(got < 1, ref.depth < 1) or ((got < 1) != (ref.depth < 1))[ok].sum() == 0
    off = np.abs(got - ref.depth) > ref.tolerance()
    assert not (off & ok).any(), f"{(off & ok).sum()} decided pixels off by up to {np.abs(got - ref.depth)[ok].max()}"


CASES = [dict(method=m, two_sided=t, wrap=w) for m in volumes.METHODS for t in (True, False) for w in (True, False)]


@pytest.mark.parametrize("light", [SUN, LAMP], ids=["sun", "lamp"])
@pytest.mark.parametrize("case", CASES, ids=[f"{c['method']}-{'one' if c['two_sided'] else 'two'}pass-"
                                             f"{'wrap' if c['wrap'] else 'sat'}" for c in CASES])
def test_the_stencil_counts_match_numpy_exactly(world, light, case):
    got, ref, fr, _ = gpu_and_reference(world, light, volumes.Settings(**case))
    assert_exact(got, ref, f"{case}")
    assert (ref.stencil != 0).sum() > 300, "the scene has shadows to count"


@pytest.mark.parametrize("light", [SUN, LAMP], ids=["sun", "lamp"])
def test_zpass_and_zfail_agree_with_the_eye_outside_and_the_lit_pass_follows_the_stencil(world, light):
    r, drawer, sc = world
    zp, zp_ref, _, depth = gpu_and_reference(world, light, volumes.Settings(method="zpass"))
    zf, zf_ref, fr, _ = gpu_and_reference(world, light, volumes.Settings(method="zfail"))
    seen = depth.buffer.winner >= 0        # (on the background z-pass counts a lamp's rays that leave by no cap)
    decided = ~zp_ref.undecided & ~zf_ref.undecided & seen
    assert np.array_equal(zp[decided], zf[decided])
    lit = r.read()
    r.clear(volumes.BACKGROUND)
    r.draw(sc.everything, fr.camera, ())
    ambient = r.read()
    r.clear(volumes.BACKGROUND)
    r.draw(sc.everything, fr.camera, [light])
    full = r.read()
    shadow = (zf != 0) & (depth.buffer.winner >= 0)
    lit_px = volumes.lit_reference(zf, depth)
    assert np.array_equal(lit[shadow], ambient[shadow]), "a pixel with a count kept its ambient colour"
    assert np.array_equal(lit[lit_px], full[lit_px]), "a pixel counted 0 got the lit pass"


def test_a_finite_far_plane_clips_zfails_volumes_and_numpy_predicts_the_loss(world):
    s = volumes.Settings(method="zfail", infinite=False, far=9.0)
    got, ref, fr, _ = gpu_and_reference(world, LAMP, s)
    assert_exact(got, ref, "finite far plane")
    right, right_ref, _, _ = gpu_and_reference(world, LAMP, s.but(infinite=True))
    lost = (got != right) & ~ref.undecided & ~right_ref.undecided
    assert lost.sum() > 200, f"the far plane should clip the lamp's back caps away: {lost.sum()} pixels changed"


def test_the_eye_inside_a_volume_inverts_zpass_and_not_zfail(world):
    r, drawer, sc = world
    sphere = next(o for o in sc.objects if o.name == "sphere")
    centre = sphere.model[:3, 3]
    towards = np.asarray(SUN.vector[:3]) / np.linalg.norm(SUN.vector[:3])
    eye = centre - 0.62 * towards                  # between the sphere and the floor, in its shadow
    cam = scene.Camera(tuple(eye), tuple(eye + np.array([towards[0], -0.2, towards[2]])), fovy=70.0)
    zp, zp_ref, _, _ = gpu_and_reference(world, SUN, volumes.Settings(method="zpass"), cam)
    zf, zf_ref, _, depth = gpu_and_reference(world, SUN, volumes.Settings(method="zfail"), cam)
    assert_exact(zp, zp_ref, "z-pass, eye inside")
    assert_exact(zf, zf_ref, "z-fail, eye inside")
    seen = depth.buffer.winner >= 0
    assert np.mean(zp[seen] == 255) > 0.3, "z-pass: the lit surfaces count -1 (DECR_WRAP: 255)"
    assert np.mean(zf[seen] == 0) > 0.3, "z-fail: the lit surfaces count 0"
    assert ((zp != 0) != (zf != 0))[seen].mean() > 0.5, "z-pass inverts shadow and light"


@pytest.mark.parametrize("leak", [dict(front_cap=False), dict(back_cap=False), dict(lost_edges=3)],
                         ids=["no front cap", "no back cap", "3 edges lost"])
def test_a_volume_made_to_leak_gives_counts_the_oracle_catches(world, leak):
    s = volumes.Settings(method="zfail")
    watertight = gpu_and_reference(world, LAMP, s)[1]
    got, leaky_ref, _, _ = gpu_and_reference(world, LAMP, s.but(**leak))
    assert_exact(got, leaky_ref, f"leaky volume {leak}")        # the GPU does what the leaky volume says ...
    caught = (got != watertight.stencil) & ~watertight.undecided & ~leaky_ref.undecided
    assert caught.sum() > 20, f"{leak}: only {caught.sum()} pixels differ from the watertight counts"


def test_one_pass_with_saturating_ops_loses_counts_that_wrap_keeps(world):
    sat, sat_ref, _, _ = gpu_and_reference(world, LAMP, volumes.Settings(method="zfail", wrap=False))
    wrap, wrap_ref, _, _ = gpu_and_reference(world, LAMP, volumes.Settings(method="zfail"))
    decided = ~sat_ref.undecided & ~wrap_ref.undecided
    wrong = (sat != wrap) & decided
    assert wrong.sum() > 50, "DECR clamped at 0 before its INCR arrived: counts differ from the wrapped ones"
    assert np.all((sat_ref.ins - sat_ref.outs)[decided & (wrap == 0)] == 0)


def test_settings_refuse_what_is_not_a_setting():
    with pytest.raises(ValueError, match="zpass, zfail"):
        volumes.Settings(method="carmack")
    with pytest.raises(ValueError, match="True or False"):
        volumes.Settings(wrap="yes")
    with pytest.raises(ValueError, match="lost_edges"):
        volumes.Settings(lost_edges=-1)
    with pytest.raises(ValueError, match="near plane"):
        volumes.volume_camera(scene.Camera(), far=0.05)


def test_raster_weights_and_facing_follow_the_triangle():
    """The reference rasteriser on one known triangle: coverage, winding, perspective-correct weights."""
    clip = np.array([[[-0.5, -0.5, 0.0, 1.0], [0.5, -0.5, 0.0, 1.0], [0.0, 0.5, 0.0, 1.0]]])
    f = raster.fragments(clip, (16, 16))
    inside = f.select(f.inside)
    assert inside.front.all() and 30 <= len(inside) <= 34      # area 0.5 of the NDC square's 4: 256 / 8
    assert np.allclose(inside.weights.sum(axis=1), 1) and np.all(inside.weights > 0)
    back = raster.fragments(clip[:, ::-1], (16, 16))
    assert not back.select(back.inside).front.any()
    behind = raster.fragments(-clip, (16, 16))          # every corner with w < 0: behind the eye, nothing drawn
    assert not behind.inside.any()
