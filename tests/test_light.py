"""Light vectors as OpenGL's GL_POSITION: w = 0 the direction towards the light, w = 1 its position.

The GPU's Phong shading is compared pixel by pixel with the numpy reference scene.phong on a flat floor whose
every pixel's world point is known (the pixel's ray meets y = 0), for lights above and below it.
"""
import numpy as np
import pytest

from glfx import meshes, scene, transforms as T

SIZE = (96, 96)
MATERIAL = scene.Material((0.9, 0.8, 0.7, 1.0), ambient=0.2, specular=0.3, shininess=16.0)
CAMERA = scene.Camera(eye=(0.4, 3.0, 2.0), target=(0.0, 0.0, 0.0))


@pytest.fixture(scope="module")
def renderer(ctx):
    r = scene.Renderer(SIZE)
    yield r
    r.close()


def floor_points(camera, size):
    """The world point on y = 0 under each pixel centre (H, W, 3), and whether the ray meets the floor ahead."""
    w, h = size
    xs, ys = np.meshgrid((np.arange(w) + 0.5) / w * 2 - 1, 1 - (np.arange(h) + 0.5) / h * 2)
    inv = np.linalg.inv(camera.projection(w / h) @ camera.view())
    ndc = np.stack([xs, ys, np.full_like(xs, -1.0), np.ones_like(xs)], -1)
    near = ndc @ inv.T
    near = near[..., :3] / near[..., 3:]
    eye = np.asarray(camera.eye, np.float64)
    ray = near - eye
    t = -eye[1] / ray[..., 1]
    return eye + t[..., None] * ray, t > 0


def lit_floor(renderer, light):
    floor = scene.Object(meshes.floor(40.0), material=MATERIAL, name="floor")
    img = renderer.render([floor], CAMERA, [light], background=(0, 0, 0, 1))
    return img[..., :3].astype(np.float64) / 255


def reference(light):
    pts, ahead = floor_points(CAMERA, SIZE)
    rgb = scene.phong(MATERIAL.color[:3], pts.reshape(-1, 3), np.tile([0.0, 1.0, 0.0], (pts[..., 0].size, 1)),
                      CAMERA.eye, [light], MATERIAL)
    return np.clip(rgb.reshape(*pts.shape), 0, 1), ahead


@pytest.mark.parametrize("above, below", [
    (scene.Light((0.0, 1.0, 0.0, 0.0)), scene.Light((0.0, -1.0, 0.0, 0.0))),
    (scene.Light.directional((0.5, 1.0, 0.3)), scene.Light.directional((-0.5, -1.0, -0.3))),
    (scene.Light.point((0.5, 2.0, 0.3)), scene.Light.point((0.5, -2.0, 0.3))),
])
def test_an_upward_floor_is_lit_from_above_and_matches_the_numpy_phong(renderer, above, below):
    up, down = lit_floor(renderer, above), lit_floor(renderer, below)
    for light, img in ((above, up), (below, down)):
        want, ahead = reference(light)
        err = np.abs(img - want)[ahead].max() * 255
        assert err <= 2.0, f"GPU and numpy Phong differ by {err:.2f}/255 for the light {light.vector}"
    assert up.mean() > 2 * down.mean(), f"lit from above {up.mean():.3f} must be brighter than from below {down.mean():.3f}"
    # under a light below the floor only the ambient term remains: ambient * base, everywhere
    np.testing.assert_allclose(down[reference(below)[1]], np.broadcast_to(0.2 * np.array(MATERIAL.color[:3]),
                               down[reference(below)[1]].shape), atol=1.5 / 255)


def test_directional_means_towards_the_light():
    sun = scene.Light.directional((0.0, 2.0, 0.0))
    assert sun.vector == (0.0, 2.0, 0.0, 0.0) and sun.is_directional
    # straight overhead: N.L = 1 on an upward floor, so diffuse = base
    got = scene.phong((1.0, 1.0, 1.0), [[0.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]], (0.0, 5.0, 1.0), [sun],
                      scene.Material(ambient=0.0, specular=0.0))
    np.testing.assert_allclose(got, [[1.0, 1.0, 1.0]])
    with pytest.raises(ValueError, match="towards the light"):
        scene.Light.directional((0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="towards the light"):
        scene.Light.directional((0.0, 1.0))


def test_a_homogeneous_point_is_divided_by_its_w():
    assert scene.Light((2.0, 4.0, 6.0, 2.0)).vector == (1.0, 2.0, 3.0, 1.0)
    assert scene.Light((2.0, 4.0, 6.0, -2.0)).vector == (-1.0, -2.0, -3.0, 1.0)
    with pytest.raises(ValueError, match="finite"):
        scene.Light((0.0, 1.0, 0.0, np.nan))


def test_mirrored_light_keeps_the_convention():
    sun = scene.Light.directional((0.3, 1.0, 0.2))
    under = sun.transformed(T.mirror((0.0, 1.0, 0.0, 0.0)))
    np.testing.assert_allclose(under.vector, (0.3, -1.0, 0.2, 0.0))   # the mirrored sun lies below the floor
