"""Meshes as numpy arrays: positions, outward unit normals, texture coordinates, counter-clockwise triangles."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import transforms as T
from .i18n import _

MAX_SEGMENTS = 1024   # divisions, stacks, slices, rings or sides of one mesh: a million vertices at most


@dataclass(eq=False)
class Mesh:
    """Triangles: positions (N, 3), unit normals (N, 3), uvs (N, 2), indices (M, 3) counter-clockwise from outside."""

    positions: np.ndarray
    normals: np.ndarray
    indices: np.ndarray
    uvs: np.ndarray = None
    name: str = "mesh"

    def __post_init__(self):
        self.positions = _rows(self.positions, "positions", 3)
        self.normals = _rows(self.normals, "normals", 3)
        n = len(self.positions)
        self.uvs = np.zeros((n, 2), np.float32) if self.uvs is None else _rows(self.uvs, "uvs", 2)
        indices = np.asarray(self.indices)
        if indices.size and (indices.dtype.kind not in "iu" or indices.min() < 0 or indices.max() >= n):
            raise ValueError(_("every index must be a whole number from 0 to {last} (a vertex of the mesh)").format(
                                 last=n - 1))
        self.indices = np.ascontiguousarray(indices, np.uint32).reshape(-1, 3)
        if len(self.normals) != n or len(self.uvs) != n:
            raise ValueError(_("positions, normals and uvs must have one row per vertex"))

    @property
    def triangle_count(self) -> int:
        return len(self.indices)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The axis-aligned box (min corner, max corner) of the positions."""
        return self.positions.min(axis=0).astype(np.float64), self.positions.max(axis=0).astype(np.float64)


def _rows(values, name: str, k: int) -> np.ndarray:
    """An (N, k) float32 array of finite numbers, or ValueError naming the array."""
    a = T.vector(values, name)
    if a.size % k:
        raise ValueError(_("{name} must be an (N, {k}) array, got {count} numbers").format(
                             name=name, k=k, count=a.size))
    return np.ascontiguousarray(a, np.float32).reshape(-1, k)


def _orient(positions, normals, tris):
    """Flip triangles whose winding disagrees with their vertex normals, so all are counter-clockwise outside."""
    p = positions[tris]
    face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    flip = np.einsum("ij,ij->i", face, normals[tris].sum(axis=1)) < 0
    tris = tris.copy()
    tris[flip] = tris[flip][:, ::-1]
    return tris


def _grid(rows, cols):
    """Two triangles per cell of a (rows+1) x (cols+1) vertex grid, cell-major."""
    i, j = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = (i * (cols + 1) + j).ravel()
    b, c, d = a + cols + 1, a + cols + 2, a + 1
    return np.concatenate([np.c_[a, b, c], np.c_[a, c, d]])


def floor(size=4.0, divisions: int = 1, y: float = 0.0) -> Mesh:
    """A square floor in the plane y = const facing +y, split into divisions x divisions cells."""
    size, y = T.positive(size, _("floor size")), T.number(y, _("floor height y"))
    divisions = T.whole(divisions, _("floor divisions"), 1, MAX_SEGMENTS)
    t = np.linspace(-size / 2, size / 2, divisions + 1)
    x, z = np.meshgrid(t, t, indexing="ij")
    pos = np.c_[x.ravel(), np.full(x.size, y), z.ravel()]
    nrm = np.tile([0.0, 1.0, 0.0], (len(pos), 1))
    uv = np.c_[(x.ravel() / size + 0.5), (z.ravel() / size + 0.5)]
    return Mesh(pos, nrm, _orient(pos, nrm, _grid(divisions, divisions)), uv, name="floor")


def quad(width=1.0, height=1.0) -> Mesh:
    """A rectangle in the xy plane centred on the origin, facing +z, with uvs (0, 0) bottom-left to (1, 1)."""
    w, h = T.positive(width, _("quad width")) / 2, T.positive(height, _("quad height")) / 2
    pos = np.array([[-w, -h, 0], [w, -h, 0], [w, h, 0], [-w, h, 0]], float)
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    nrm = np.tile([0.0, 0.0, 1.0], (4, 1))
    return Mesh(pos, nrm, np.array([[0, 1, 2], [0, 2, 3]]), uv, name="quad")


def cube(size=1.0) -> Mesh:
    """An axis-aligned cube centred on the origin, flat-shaded (4 vertices a face)."""
    h = T.positive(size, _("cube size")) / 2
    pos, nrm, uv, tris = [], [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            u, v = np.zeros(3), np.zeros(3)
            u[(axis + 1) % 3], v[(axis + 2) % 3] = 1.0, 1.0
            base = len(pos)
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                pos.append(h * (n + du * u + dv * v))
                nrm.append(n)
                uv.append(((du + 1) / 2, (dv + 1) / 2))
            tris += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    pos, nrm = np.array(pos), np.array(nrm)
    return Mesh(pos, nrm, _orient(pos, nrm, np.array(tris)), np.array(uv), name="cube")


def sphere(radius=0.5, stacks: int = 24, slices: int = 48) -> Mesh:
    """A UV sphere centred on the origin: stacks rings from pole to pole, slices segments around y."""
    radius = T.positive(radius, _("sphere radius"))
    stacks = T.whole(stacks, _("sphere stacks"), 2, MAX_SEGMENTS)
    slices = T.whole(slices, _("sphere slices"), 3, MAX_SEGMENTS)
    theta = np.linspace(0, np.pi, stacks + 1)
    phi = np.linspace(0, 2 * np.pi, slices + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    nrm = np.c_[(np.sin(t) * np.sin(p)).ravel(), np.cos(t).ravel(), (np.sin(t) * np.cos(p)).ravel()]
    uv = np.c_[(p / (2 * np.pi)).ravel(), (1 - t / np.pi).ravel()]
    tris = _grid(stacks, slices).reshape(2, stacks, slices, 3)
    # Cell (i, j) has triangles (a, b, c) and (a, c, d). At the north pole a = d, at the south pole b = c:
    # drop the degenerate one of each pole row.
    first, second = tris[0], tris[1]
    all_tris = np.concatenate([first[:-1].reshape(-1, 3), second[1:].reshape(-1, 3)])
    pos = radius * nrm
    return Mesh(pos, nrm, _orient(pos, nrm, all_tris), uv, name="sphere")


def torus(major=0.5, minor=0.2, rings: int = 48, sides: int = 24) -> Mesh:
    """A torus around the y axis: tube of radius minor whose centre circle has radius major."""
    major, minor = T.positive(major, _("torus major radius")), T.positive(minor, _("torus minor radius"))
    if not minor < major:
        raise ValueError(_("need 0 < minor < major, got minor={minor}, major={major}").format(
                             minor=minor, major=major))
    rings = T.whole(rings, _("torus rings"), 3, MAX_SEGMENTS)
    sides = T.whole(sides, _("torus sides"), 3, MAX_SEGMENTS)
    u = np.linspace(0, 2 * np.pi, rings + 1)
    v = np.linspace(0, 2 * np.pi, sides + 1)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    centre = np.c_[major * np.sin(uu).ravel(), np.zeros(uu.size), major * np.cos(uu).ravel()]
    nrm = np.c_[(np.cos(vv) * np.sin(uu)).ravel(), np.sin(vv).ravel(), (np.cos(vv) * np.cos(uu)).ravel()]
    pos = centre + minor * nrm
    uv = np.c_[(uu / (2 * np.pi)).ravel(), (vv / (2 * np.pi)).ravel()]
    return Mesh(pos, nrm, _orient(pos, nrm, _grid(rings, sides)), uv, name="torus")


# ---------------------------------------------------------------------------------------------------------------
# Adjacency: which triangles share an edge (shadow volumes find silhouettes with it)
# ---------------------------------------------------------------------------------------------------------------
def weld(mesh: Mesh, decimals: int = 5) -> np.ndarray:
    """For each vertex, the index of the first vertex at the same position (to `decimals` places): seams, poles
    and a flat-shaded cube's corners, which carry one vertex per face, become one corner shared by every triangle."""
    key = np.round(mesh.positions.astype(np.float64), decimals) + 0.0    # + 0.0: -0.0 and 0.0 are one corner
    _keys, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return first[inverse.reshape(-1)].astype(np.int64)


def welded_triangles(mesh: Mesh, decimals: int = 5) -> np.ndarray:
    """The mesh's triangles (M, 3) over welded corners (see weld), in their order; none is degenerate after welding
    for the course's meshes (a triangle with two corners welded together would raise)."""
    tris = weld(mesh, decimals)[mesh.indices.astype(np.int64)]
    bad = (tris[:, 0] == tris[:, 1]) | (tris[:, 1] == tris[:, 2]) | (tris[:, 2] == tris[:, 0])
    if bad.any():
        raise ValueError(_("{count} triangles of {name} collapse when their corners are welded").format(
            count=int(bad.sum()), name=mesh.name))
    return tris


def edge_twins(triangles) -> np.ndarray:
    """(M, 3): for edge k of triangle t (corner k to corner k + 1), the index 3 t' + k' of the same edge run the other
    way in its neighbour t', or -1 where it has none (an open border). Raises if an edge is used twice one way."""
    tris = np.asarray(triangles, np.int64).reshape(-1, 3)
    a, b = tris.reshape(-1), np.roll(tris, -1, axis=1).reshape(-1)
    n = int(tris.max(initial=0)) + 1
    key, twin_key = a * n + b, b * n + a
    order = np.argsort(key, kind="stable")
    sorted_keys = key[order]
    if np.any(sorted_keys[1:] == sorted_keys[:-1]):
        raise ValueError(_("an edge is used twice in the same direction: the triangles are not consistently "
                           "wound, or more than two meet at an edge"))
    at = np.clip(np.searchsorted(sorted_keys, twin_key), 0, len(key) - 1)
    found = sorted_keys[at] == twin_key
    return np.where(found, order[at], -1).reshape(-1, 3)


def is_closed(triangles) -> bool:
    """Is the surface closed (watertight): every edge shared by exactly two triangles, run once each way?"""
    try:
        return bool(np.all(edge_twins(triangles) >= 0))
    except ValueError:
        return False
