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
TILE = 4                # pixels are visited in tiles of TILE x TILE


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


def _near_clipped(c):
    """The corners of each triangle cut by the near plane (z >= -w, Sutherland and Hodgman): (K, 6, 4) points and
    (K, 6) which of them exist. What lies in front of the near plane projects inside their box."""
    d = c[:, :, 2] + c[:, :, 3]                        # >= 0 on the near plane's inner side
    pts, keep = [], []
    for i in range(3):
        j = (i + 1) % 3
        di, dj = d[:, i], d[:, j]
        pts.append(c[:, i])
        keep.append(di >= 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(di != dj, di / (di - dj), 0.0)
        pts.append(c[:, i] + t[:, None] * (c[:, j] - c[:, i]))
        keep.append((di >= 0) != (dj >= 0))
    return np.stack(pts, axis=1), np.stack(keep, axis=1)


def _boxes(c, w, h):
    """Each triangle's pixel box (x0, y0, x1, y1), half-open, top-down: around what is left of it in front of the
    near plane (a triangle reaching behind the eye is cut there first)."""
    pts, keep = _near_clipped(c)
    keep &= pts[:, :, 3] > 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        xs = (pts[:, :, 0] / pts[:, :, 3] + 1) * 0.5 * w
        ys = (1 - pts[:, :, 1] / pts[:, :, 3]) * 0.5 * h
    big = 1e9
    x0 = np.where(keep, np.nan_to_num(xs, nan=big), big).min(axis=1)
    x1 = np.where(keep, np.nan_to_num(xs, nan=-big), -big).max(axis=1)
    y0 = np.where(keep, np.nan_to_num(ys, nan=big), big).min(axis=1)
    y1 = np.where(keep, np.nan_to_num(ys, nan=-big), -big).max(axis=1)
    box = np.stack([np.floor(x0 - 1), np.floor(y0 - 1), np.ceil(x1 + 1), np.ceil(y1 + 1)], axis=1)
    box = np.clip(np.nan_to_num(box), [0, 0, 0, 0], [w, h, w, h])
    empty = ~keep.any(axis=1) | (box[:, 2] <= box[:, 0]) | (box[:, 3] <= box[:, 1])
    box[empty] = 0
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


def fragments(clip, size) -> Fragments:
    """Every (triangle, pixel) pair whose pixel centre the triangle covers, after near and far clipping, and the
    near misses (pixel centres just outside, which a GPU might still cover: Fragments.inside is False for them).

    clip: (K, 3, 4) clip-space corners (the projection @ view @ model of each corner, w included); size:
    (width, height). The pixels are visited TILE x TILE at a time, skipping the tiles wholly outside an edge (a
    shadow volume's long thin sides would otherwise visit their whole bounding box).
    """
    c, w, h = _check(clip, size)
    inv, det, ok = _inverse(c)
    box = _boxes(c, w, h)
    tiles = np.stack([box[:, 0] // TILE, box[:, 1] // TILE, -(-box[:, 2] // TILE), -(-box[:, 3] // TILE)], axis=1)
    count = np.where(ok, (tiles[:, 2] - tiles[:, 0]) * (tiles[:, 3] - tiles[:, 1]), 0)
    planes = _planes(c, inv, w, h)
    parts, start, cum = [], 0, np.cumsum(count)
    while start < len(c):
        stop = max(start + 1, int(np.searchsorted(cum, (cum[start - 1] if start else 0) + CHUNK // TILE ** 2,
                                                  side="right")))
        idx = np.arange(start, min(stop, len(c)))
        tri, x, y = _tile_pixels(inv, tiles, count, idx, w, h)
        parts.append(_chunk(c, planes, det, tri, x, y, w, h))
        start = stop
    cat = [np.concatenate([p[i] for p in parts] + [np.zeros(0)]) for i in range(9)]
    return Fragments(cat[0].astype(np.int64), cat[1].astype(np.int64), cat[2], cat[3].astype(bool),
                     cat[4].astype(bool), cat[5].reshape(-1, 3), cat[6], cat[7].reshape(-1, 3), cat[8], (w, h),
                     det > 0)


def _tile_pixels(inv, tiles, count, idx, w, h):
    """(triangle, column, row) of every pixel of the tiles of these triangles that an edge does not rule out."""
    idx = idx[count[idx] > 0]
    n = count[idx]
    tri = np.repeat(idx, n)
    local = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
    tw = tiles[tri, 2] - tiles[tri, 0]
    tx, ty = (tiles[tri, 0] + local % tw) * TILE, (tiles[tri, 1] + local // tw) * TILE
    # the tile's four extreme pixel centres; an edge whose signed distance is below -EDGE_PX at all four rules it out
    xs = np.stack([tx + 0.5, np.minimum(tx + TILE, w) - 0.5], axis=1) * 2.0 / w - 1.0
    ys = 1.0 - np.stack([ty + 0.5, np.minimum(ty + TILE, h) - 0.5], axis=1) * 2.0 / h
    g = inv[tri]
    grad = np.maximum(np.hypot(g[:, :, 0] * 2.0 / w, g[:, :, 1] * 2.0 / h), 1e-300)
    best = np.full(g.shape[:2], -np.inf)
    for i in range(2):
        for j in range(2):
            lam = g[:, :, 0] * xs[:, i, None] + g[:, :, 1] * ys[:, j, None] + g[:, :, 2]
            best = np.maximum(best, lam / grad)
    keep = np.all(best > -EDGE_PX, axis=1)
    tri, tx, ty = tri[keep], tx[keep], ty[keep]
    k = np.arange(TILE * TILE)
    x = (tx[:, None] + k % TILE).ravel()
    y = (ty[:, None] + k // TILE).ravel()
    tri = np.repeat(tri, TILE * TILE)
    on = (x < w) & (y < h)
    return tri[on], x[on], y[on]


def _planes(c, inv, w, h):
    """Per triangle, its weights and depth as planes over pixel columns and rows: l_i = a x + b y + e (x, y the pixel
    indices, centres at + 0.5), the pixels per unit of each l_i (for distances to the edges), and z_ndc likewise."""
    sx, sy = 2.0 / w, -2.0 / h
    a, b = inv[:, :, 0] * sx, inv[:, :, 1] * sy
    e = inv[:, :, 0] * (0.5 * sx - 1.0) + inv[:, :, 1] * (1.0 + 0.5 * sy) + inv[:, :, 2]
    lam = np.stack([a, b, e], axis=2)                                   # (K, 3 weights, 3 coefficients)
    unit = 1.0 / np.maximum(np.hypot(a, b), 1e-300)                    # (K, 3): pixels per unit of l_i
    z = np.einsum("kic,ki->kc", lam, c[:, :, 2])                       # (K, 3): z_ndc = za x + zb y + ze
    return lam, unit, z


def _chunk(c, planes, det, tri, x, y, w, h):
    if not len(tri):
        return [np.zeros(0)] * 9
    lam_k, unit_k, z_k = planes
    coef = lam_k[tri]
    lam = coef[:, :, 0] * x[:, None] + coef[:, :, 1] * y[:, None] + coef[:, :, 2]
    # signed distance in pixels to each edge line; l_i is 0 on the edge opposite corner i, so edge k (corner k to
    # k + 1) is l_(k + 2)
    signed = (lam * unit_k[tri])[:, [2, 0, 1]]
    near = np.all(signed > -EDGE_PX, axis=1) & (np.abs(lam).sum(axis=1) > 0)
    tri, x, y, lam, signed = tri[near], x[near], y[near], lam[near], signed[near]
    inside = np.all(lam > 0, axis=1)
    zc = z_k[tri]
    z = zc[:, 0] * x + zc[:, 1] * y + zc[:, 2]
    zgrad = np.hypot(zc[:, 0], zc[:, 1])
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
