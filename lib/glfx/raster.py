"""A numpy rasteriser of clip-space triangles: the reference chapter 07's GPU pixels are checked against.

It takes triangles as OpenGL's clipper sees them, four homogeneous coordinates a corner (x, y, z, w) after the
projection, so corners at infinity (w = 0, a shadow volume's far end) and triangles reaching behind the eye need no
special case: it is homogeneous rasterisation (Olano and Greer 1997). For a pixel centre p = (x_ndc, y_ndc, 1) and
the 3x3 matrix M of the corners' (x, y, w), the weights l = M^-1 p say where p falls: inside the triangle when all
three are > 0, and then the point of the triangle seen there has depth z_ndc = sum(l_i z_i) (and w = 1). The sign of
det M is the triangle's facing on screen (> 0: counter-clockwise, OpenGL's front face). Near and far clipping keep
-1 <= z_ndc <= 1; the window depth is (z_ndc + 1) / 2.

Float64 here, float32 and 1/256-pixel snapping on the GPU: a pixel centre within ``EDGE_PX`` pixels of a
triangle's edge, or of the near or far plane's cut through it, may go either way, so every fragment carries its
distance to the nearest such line (``edge``) and the comparisons built on these fragments call such pixels
undecided instead of guessing. Images are top-down: pixel (row, column) has its centre at (column + 0.5, row + 0.5).
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass, fields

import numpy as np

from . import meshes
from .i18n import _

EDGE_PX = 1 / 64        # pixel centres closer than this to an edge are undecided (the GPU snaps to 1/256 px)
CHUNK = 1 << 21         # candidate pixels evaluated at once (memory: about 100 bytes each)


@dataclass
class Fragments:
    """What a list of triangles covers: one entry per (triangle, pixel) pair, in triangle order.

    tri: the triangle's index; pixel: row * width + column; depth: window depth in [0, 1]; front: counter-clockwise
    on screen; inside: the triangle covers the pixel centre (False: a near miss, within EDGE_PX outside it, which
    the GPU might still draw); edges: (F, 3) distances in pixels from the pixel centre to the triangle's edges (edge
    k runs from corner k to corner k + 1); clip: the distance to the near or far plane's cut through it (inf if
    none); weights: (F, 3) the perspective-correct barycentric weights of its corners (they sum to 1); slope: how
    much the window depth changes from one pixel to the next across the triangle. size: (width, height); facing:
    (K,) each triangle's facing on screen (True: counter-clockwise), for every triangle given.
    """

    tri: np.ndarray
    pixel: np.ndarray
    depth: np.ndarray
    front: np.ndarray
    inside: np.ndarray
    edges: np.ndarray
    clip: np.ndarray
    weights: np.ndarray
    slope: np.ndarray
    size: tuple
    facing: np.ndarray

    def __len__(self) -> int:
        return len(self.tri)

    @property
    def edge(self) -> np.ndarray:
        """The distance in pixels to the nearest edge or clipping line."""
        return np.minimum(self.edges.min(axis=1, initial=np.inf), self.clip)

    def select(self, keep) -> "Fragments":
        """The fragments where keep (a bool array, one per fragment) is true."""
        k = np.asarray(keep, bool)
        per = {f.name: getattr(self, f.name)[k] for f in fields(self) if f.name not in ("size", "facing")}
        return Fragments(**per, size=self.size, facing=self.facing)

    def settled(self, twins) -> np.ndarray:
        """Per fragment: does its coverage decide nothing? True when the pixel centre is EDGE_PX or more from every
        edge, or the edges it is near each have a neighbour (twins: (K, 3) from glfx.meshes.edge_twins over the
        same triangles) facing the same way on screen, which covers the pixel if this one does not; and it is not
        near a clipping line. Across such an edge a closed surface goes on the same way: the count or depth holds."""
        t = np.asarray(twins, np.int64).reshape(-1, 3)[self.tri]
        near = self.edges < EDGE_PX
        other = np.where(t >= 0, t // 3, 0)
        same_way = (t >= 0) & (self.facing[other] == self.front[:, None])
        return np.all(~near | same_way, axis=1) & (self.clip >= EDGE_PX)


def _check(clip, size):
    c = np.asarray(clip, np.float64)
    if c.ndim != 3 or c.shape[1:] != (3, 4):
        raise ValueError(_("clip-space triangles are an array of shape (K, 3, 4), got {shape}").format(
            shape=c.shape))
    w, h = int(size[0]), int(size[1])
    if w < 1 or h < 1:
        raise ValueError(_("size must be (width, height) in pixels, got {size!r}").format(size=size))
    return c, w, h


def _boxes(c, w, h):
    """Each triangle's pixel box (x0, y0, x1, y1), half-open, top-down; the whole window for corners at w <= 0."""
    wc = c[:, :, 3]
    ahead = np.all(wc > 0, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        xs = np.where(ahead[:, None], (c[:, :, 0] / wc + 1) * 0.5 * w, 0.0)
        ys = np.where(ahead[:, None], (1 - c[:, :, 1] / wc) * 0.5 * h, 0.0)
    x0 = np.where(ahead, np.floor(xs.min(axis=1) - 1), 0)
    x1 = np.where(ahead, np.ceil(xs.max(axis=1) + 1), w)
    y0 = np.where(ahead, np.floor(ys.min(axis=1) - 1), 0)
    y1 = np.where(ahead, np.ceil(ys.max(axis=1) + 1), h)
    box = np.stack([np.clip(x0, 0, w), np.clip(y0, 0, h), np.clip(x1, 0, w), np.clip(y1, 0, h)], axis=1)
    return box.astype(np.int64)


def _inverse(c):
    """M^-1 for each triangle (M: rows x, y, w; columns the corners), det M; singular ones (edge-on) dropped."""
    m = np.transpose(c[:, :, [0, 1, 3]], (0, 2, 1))
    det = np.linalg.det(m)
    scale = np.abs(m).max(axis=(1, 2)) ** 3
    ok = np.abs(det) > 1e-12 * np.maximum(scale, 1e-300)
    inv = np.zeros_like(m)
    inv[ok] = np.linalg.inv(m[ok])
    return inv, det, ok


def fragments(clip, size, *, keep_depth_outside: bool = False) -> Fragments:
    """Every (triangle, pixel) pair whose pixel centre the triangle covers, after near and far clipping.

    clip: (K, 3, 4) clip-space corners (the projection @ view @ model of each corner, w included); size:
    (width, height). keep_depth_outside=True keeps fragments beyond the near or far plane (a depth clamp).
    """
    c, w, h = _check(clip, size)
    inv, det, ok = _inverse(c)
    box = _boxes(c, w, h)
    area = np.where(ok, (box[:, 2] - box[:, 0]) * (box[:, 3] - box[:, 1]), 0)
    parts = []
    start = 0
    cum = np.cumsum(area)
    while start < len(c):
        stop = max(start + 1, int(np.searchsorted(cum, (cum[start - 1] if start else 0) + CHUNK, side="right")))
        parts.append(_chunk(c, inv, det, box, area, np.arange(start, min(stop, len(c))), w, h, keep_depth_outside))
        start = stop
    cat = [np.concatenate([p[i] for p in parts] + [np.zeros(0)]) for i in range(9)]
    return Fragments(cat[0].astype(np.int64), cat[1].astype(np.int64), cat[2], cat[3].astype(bool),
                     cat[4].astype(bool), cat[5].reshape(-1, 3), cat[6], cat[7].reshape(-1, 3), cat[8], (w, h),
                     det > 0)


def _chunk(c, inv, det, box, area, idx, w, h, keep_outside):
    idx = idx[area[idx] > 0]
    n = area[idx]
    if not len(idx):
        return [np.zeros(0)] * 9
    tri = np.repeat(idx, n)
    local = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
    bw = (box[tri, 2] - box[tri, 0])
    x = box[tri, 0] + local % bw
    y = box[tri, 1] + local // bw
    p = np.stack([(x + 0.5) * 2.0 / w - 1.0, 1.0 - (y + 0.5) * 2.0 / h, np.ones(len(x))], axis=1)
    lam = np.einsum("fij,fj->fi", inv[tri], p)
    # signed distance in pixels to each edge line: l_i / |grad l_i|, the gradient per pixel of the linear l_i(p);
    # l_i is 0 on the edge opposite corner i, so edge k (corner k -> k + 1) is l_(k + 2)
    grad = np.hypot(inv[tri][:, :, 0] * 2.0 / w, inv[tri][:, :, 1] * 2.0 / h)
    signed = (lam / np.maximum(grad, 1e-300))[:, [2, 0, 1]]
    near = np.all(signed > -EDGE_PX, axis=1) & (np.abs(lam).sum(axis=1) > 0)
    tri, x, y, lam, signed = tri[near], x[near], y[near], lam[near], signed[near]
    inside = np.all(lam > 0, axis=1)
    z = np.einsum("fi,fi->f", lam, c[tri, :, 2])
    g = inv[tri]
    zgrad = np.hypot(np.einsum("fi,fi->f", g[:, :, 0], c[tri, :, 2]) * 2.0 / w,
                     np.einsum("fi,fi->f", g[:, :, 1], c[tri, :, 2]) * 2.0 / h)
    if keep_outside:
        to_clip = np.full(len(z), np.inf)
    else:
        to_clip = np.minimum(np.abs(z + 1), np.abs(1 - z)) / np.maximum(zgrad, 1e-300)
        within = (z >= -1) & (z <= 1)
        inside &= within
        keep = within | (to_clip < EDGE_PX)
        tri, x, y, lam, z, signed, to_clip, zgrad, inside = (
            a[keep] for a in (tri, x, y, lam, z, signed, to_clip, zgrad, inside))
    with np.errstate(divide="ignore", invalid="ignore"):
        weights = lam / lam.sum(axis=1, keepdims=True)   # perspective-correct (corners at world w = 1)
    return [tri, y * w + x, (z + 1) * 0.5, det[tri] > 0, inside, np.abs(signed).reshape(-1), to_clip,
            weights.reshape(-1), zgrad * 0.5]


@dataclass
class DepthBuffer:
    """The nearest fragment at each pixel: depth (H, W) (1.0 where nothing was drawn), which fragment it was
    (winner, -1 for none), its triangle (tri, -1 for none), the pixels where the GPU could pick another (unsure:
    the winner near its triangle's edge, or the runner-up closer than ``gap`` in depth), and the winner's depth
    slope per pixel (0 where nothing was drawn)."""

    depth: np.ndarray
    winner: np.ndarray
    tri: np.ndarray
    unsure: np.ndarray
    slope: np.ndarray

    def tolerance(self, base: float = 1e-6, snap: float = 1 / 128) -> np.ndarray:
        """How far a GPU depth may be from this one: base (float32 and 24-bit rounding) plus the slope times snap
        pixels (the GPU snaps corners to 1/256 pixel: a steep triangle's depth moves with it)."""
        return base + self.slope * snap


def zbuffer(frags: Fragments, *, gap: float = 2e-6, twins=None) -> DepthBuffer:
    """glDepthFunc(GL_LESS) with depth writes over these fragments: the nearest one at each pixel wins.

    A pixel is unsure when its winner is near an edge its surface does not go on across (Fragments.settled with
    twins, the triangles' edge neighbours from glfx.meshes.edge_twins; without them, near any edge), when a near
    miss in front of the winner might be drawn instead, or when the runner-up is within gap of the winner's depth.
    """
    w, h = frags.size
    depth = np.ones(h * w)
    winner = np.full(h * w, -1, np.int64)
    unsure = np.zeros(h * w, bool)
    settled = frags.edge >= EDGE_PX if twins is None else frags.settled(twins)
    ins = np.flatnonzero(frags.inside)
    if len(ins):
        order = ins[np.lexsort((frags.depth[ins], frags.pixel[ins]))]
        pix = frags.pixel[order]
        first = np.r_[True, pix[1:] != pix[:-1]]
        best = order[first]
        depth[frags.pixel[best]] = frags.depth[best]
        winner[frags.pixel[best]] = best
        unsure[frags.pixel[best]] = ~settled[best]
        runner = order[np.r_[False, ~first[1:] & first[:-1]]]        # the runner-up of each pixel, if any
        unsure[frags.pixel[runner[frags.depth[runner] - depth[frags.pixel[runner]] < gap]]] = True
    miss = np.flatnonzero(~frags.inside & ~settled)
    unsure[frags.pixel[miss[frags.depth[miss] < depth[frags.pixel[miss]] + gap]]] = True
    have = winner >= 0
    pick = np.maximum(winner, 0)
    tri = np.where(have, frags.tri[pick] if len(frags) else -1, -1)
    slope = np.where(have, frags.slope[pick] if len(frags) else 0.0, 0.0)
    return DepthBuffer(depth.reshape(h, w), winner.reshape(h, w), tri.reshape(h, w), unsure.reshape(h, w),
                       slope.reshape(h, w))


def clip_triangles(matrix, corners) -> np.ndarray:
    """(K, 3, 4) clip-space corners of triangles (K, 3, 3) points or (K, 3, 4) homogeneous ones, through a 4x4."""
    p = np.asarray(corners, np.float64)
    if p.shape[-1] == 3:
        p = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], axis=-1)
    return p @ np.asarray(matrix, np.float64).T


def f32(m) -> np.ndarray:
    """A matrix or array as the GPU holds it (rounded to float32), back in float64."""
    return np.asarray(m, np.float32).astype(np.float64)


@dataclass
class Surfaces:
    """Objects (anything with .mesh and .model) rasterised together: their fragments, where each object's
    triangles start in the joint numbering (offsets, by id of the object), and the edge neighbours (twins)."""

    frags: Fragments
    objects: list
    offsets: dict
    starts: np.ndarray
    twins: np.ndarray

    def owner(self, tri) -> np.ndarray:
        """The index (in objects) of the object each joint triangle index belongs to."""
        return np.searchsorted(self.starts, np.asarray(tri, np.int64), side="right") - 1


def surfaces(objects, clip_from_world, size) -> Surfaces:
    """Every triangle of the objects through clip_from_world @ model (each rounded to float32, as uploaded)."""
    objects = list(objects)
    m = f32(clip_from_world)
    clips, twins, offsets, starts, start = [], [], {}, [], 0
    for obj in objects:
        corners = obj.mesh.positions.astype(np.float64)[obj.mesh.indices.astype(np.int64)]
        clips.append(clip_triangles(m @ f32(obj.model), corners))
        t = mesh_twins(obj.mesh)
        twins.append(np.where(t >= 0, t + 3 * start, -1))
        offsets[id(obj)] = start
        starts.append(start)
        start += len(corners)
    frags = fragments(np.concatenate(clips + [np.zeros((0, 3, 4))]), size)
    return Surfaces(frags, objects, offsets, np.asarray(starts, np.int64),
                    np.concatenate(twins + [np.zeros((0, 3), np.int64)]))


_TWINS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()   # mesh -> its edge twins


def mesh_twins(mesh) -> np.ndarray:
    """(M, 3) each edge's neighbour across it (glfx.meshes.edge_twins over welded corners; -1 on a border)."""
    twins = _TWINS.get(mesh)
    if twins is None:
        twins = _TWINS[mesh] = meshes.edge_twins(meshes.welded_triangles(mesh))
    return twins
