import numpy as np
import pytest

from glfx import meshes

CLOSED = {
    "cube": meshes.cube(1.0),
    "sphere": meshes.sphere(0.5, 12, 24),
    "torus": meshes.torus(0.5, 0.2, 24, 12),
}


def _welded(mesh):
    """Triangles as indices into unique positions (seams and flat-shaded corners welded)."""
    key = np.round(mesh.positions.astype(np.float64), 5)
    _, inverse = np.unique(key, axis=0, return_inverse=True)
    return inverse.reshape(-1)[mesh.indices]


@pytest.mark.parametrize("name", CLOSED)
def test_closed_and_consistently_wound(name):
    tris = _welded(CLOSED[name])
    edges = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    directed = {tuple(e) for e in edges}
    assert len(directed) == len(edges), "a directed edge appears twice: inconsistent winding"
    for a, b in directed:
        assert (b, a) in directed, f"edge {(a, b)} has no twin: the mesh has a hole"


@pytest.mark.parametrize("name", list(CLOSED) + ["floor", "quad"])
def test_normals_unit_and_outward_ccw(name):
    mesh = CLOSED.get(name) or getattr(meshes, name)()
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1, atol=1e-5)
    p = mesh.positions.astype(np.float64)[mesh.indices]
    face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    area = np.linalg.norm(face, axis=1)
    assert np.all(area > 1e-9), "degenerate triangles"
    vertex_n = mesh.normals[mesh.indices].sum(axis=1)
    assert np.all(np.einsum("ij,ij->i", face, vertex_n) > 0), "a triangle is not counter-clockwise seen from outside"


def test_outward_for_convex_shapes():
    for mesh in (CLOSED["cube"], CLOSED["sphere"]):
        assert np.all(np.einsum("ij,ij->i", mesh.positions, mesh.normals) > 0)
    t = CLOSED["torus"]
    ring = t.positions.copy()
    ring[:, 1] = 0
    ring *= 0.5 / np.linalg.norm(ring, axis=1, keepdims=True)
    assert np.all(np.einsum("ij,ij->i", t.positions - ring, t.normals) > 0)


def test_floor_faces_up_and_bad_input():
    f = meshes.floor(2.0, divisions=4)
    assert f.triangle_count == 32 and np.allclose(f.normals, [0, 1, 0])
    with pytest.raises(ValueError):
        meshes.floor(divisions=0)
    with pytest.raises(ValueError):
        meshes.torus(0.2, 0.5)
    with pytest.raises(ValueError):
        meshes.Mesh([[0, 0, 0]], [[0, 0, 1]], [[0, 1, 2]])
