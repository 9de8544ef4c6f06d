"""Planar reflections: the object drawn a second time through a symmetry (the mirror matrix).

The slides' recipe, and every precaution it needs, one switch each (as in Kilgard's dinoshade):

1. the mirror into the stencil buffer (ref 1, ALWAYS, REPLACE), colour and depth writes off;
2. the objects through the mirror matrix where the stencil EQUALs 1, with the front face flipped (the
   symmetry reverses every triangle's winding), the lights mirrored too, and clipped to the far side of the
   mirror (gl_ClipDistance) so nothing that sinks into the floor pokes out of it;
3. the mirror itself, blended over its reflection by a reflectivity;
4. (room for the shadows of chapter 03, through ``between=``);
5. the real objects.

Conventions: a plane is (a, b, c, d) for ax + by + cz + d = 0, any scale; its positive side (where
ax + by + cz + d > 0) is the reflecting side, where the viewer and the real objects are.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from . import meshes, scene, stencil_state, transforms as T, controls as V
from .figures import RendererFigure
from .i18n import N_, _
from .switches import Switches

MAX_DEPTH = 8  # two facing mirrors: the deepest recursion drawn (a bounded loop of mirror products)


# ---------------------------------------------------------------------------------------------------------------
# The equations (numpy references)
# ---------------------------------------------------------------------------------------------------------------
def reflection_matrix(plane) -> np.ndarray:
    """The 4x4 symmetry across the plane ax + by + cz + d = 0 (any plane); (0, 1, 0, 0) gives glScalef(1, -1, 1)."""
    return T.mirror(plane)


def mirror_points(plane, points) -> np.ndarray:
    """The mirror images of (N, 3) points across the plane (numpy reference)."""
    return T.apply(reflection_matrix(plane), np.asarray(points, np.float64))


def front_face_for(matrix, front_face: str = "CCW") -> str:
    """The front-face winding to use through a matrix: flipped ("CW" for "CCW") when its determinant is negative."""
    m = np.asarray(matrix, np.float64)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise ValueError(_("need a finite 4x4 matrix, got shape {shape}").format(shape=m.shape))
    ff = scene.RenderState(front_face=front_face).front_face
    det = np.linalg.det(m[:3, :3])
    if det == 0:
        raise ValueError(_("the matrix is singular (determinant 0): it flattens objects, so no winding is defined"))
    if det > 0:
        return ff
    return "CW" if ff == "CCW" else "CCW"


def transform_plane(plane, matrix) -> np.ndarray:
    """The plane carried by a 4x4 matrix: points with p.x = 0 go to points with p'.(Mx) = 0 (p' = p M^-1)."""
    p = T.check_plane(plane)
    return p @ np.linalg.inv(np.asarray(matrix, np.float64))


def behind(plane, matrix=None) -> tuple:
    """The clip plane that keeps only what lies behind a mirror (its negative side), for gl_ClipDistance."""
    p = T.check_plane(plane, _("mirror plane")) if matrix is None else transform_plane(plane, matrix)
    return tuple(float(v) + 0.0 for v in -p)      # plain numbers, printed as numbers (+ 0.0: no -0.0)


def path_length(eye, plane, points) -> np.ndarray:
    """Eye -> mirror -> object path length of light reflected off the plane: |eye - mirror image of the object|."""
    e = np.asarray(eye, np.float64)
    return np.linalg.norm(mirror_points(plane, points) - e, axis=-1)


# ---------------------------------------------------------------------------------------------------------------
# Mirrors
# ---------------------------------------------------------------------------------------------------------------
@dataclass(eq=False)
class Mirror:
    """A flat mirror: the objects that make its surface, the plane they lie in (reflecting side positive)."""

    surface: list
    plane: tuple

    def __post_init__(self):
        if isinstance(self.surface, scene.Object):
            self.surface = [self.surface]
        self.surface = list(self.surface)
        if not self.surface or not all(isinstance(o, scene.Object) for o in self.surface):
            raise ValueError(_("a mirror's surface must be one or more glfx.scene.Object"))
        # plain numbers (+ 0.0: no -0.0), as a student reads them when printed
        self.plane = tuple(float(v) + 0.0 for v in T.check_plane(self.plane, _("mirror plane")))

    @classmethod
    def of(cls, obj: scene.Object) -> "Mirror":
        """The mirror made by a flat object (a floor, a quad): the plane of its first triangle, front side out."""
        m = obj.model
        p = T.apply(m, obj.mesh.positions[obj.mesh.indices[0]].astype(np.float64))
        n = np.cross(p[1] - p[0], p[2] - p[0])
        if np.linalg.norm(n) == 0:
            raise ValueError(_("the first triangle of {name!r} is degenerate: no plane for a mirror").format(
                name=obj.name))
        if np.linalg.det(m[:3, :3]) < 0:
            n = -n
        return cls([obj], tuple(T.plane(n, p[0])))

    @property
    def matrix(self) -> np.ndarray:
        return reflection_matrix(self.plane)


@dataclass
class ReflectionScene:
    """Objects over a reflecting floor (or before a standing mirror), a camera and a light."""

    objects: list
    floor: scene.Object
    camera: scene.Camera
    lights: list
    background: tuple = (0.08, 0.09, 0.11, 1.0)

    @property
    def everything(self) -> list:
        return [self.floor, *self.objects]


def reflection_scene(floor_size: float = 3.0, sink: float = 0.0) -> ReflectionScene:
    """A checkered mirror floor (y = 0) with a sphere, a cube and a torus (lowered by sink into the floor)."""
    floor = scene.Object(meshes.floor(floor_size), material=scene.Material((1, 1, 1, 1), specular=0.2),
                         texture=scene.checker(6), name="floor")
    objs = [
        scene.Object(meshes.sphere(0.45, 24, 48), T.translate(-0.8, 0.55, 0.3),
                     scene.Material((0.85, 0.25, 0.2, 1.0), specular=0.5), name="sphere"),
        scene.Object(meshes.cube(0.7),
                     T.translate(0.3, 0.5, -0.7) @ T.rotate(30, (0, 1, 0)) @ T.rotate(20, (1, 0, 0)),
                     scene.Material((0.25, 0.55, 0.85, 1.0)), name="cube"),
        scene.Object(meshes.torus(0.4, 0.14, 48, 24), T.translate(0.85, 0.75 - sink, 0.55) @ T.rotate(60, (1, 0, 0)),
                     scene.Material((0.95, 0.75, 0.2, 1.0)), name="torus"),
    ]
    return ReflectionScene(objs, floor, scene.Camera.orbit(-25, 24, 5.0, (0, 0.25, 0)),
                           [scene.Light.directional((0.5, 1.0, 0.6))])


@lru_cache(maxsize=16)
def _quad(width: float, height: float) -> meshes.Mesh:
    return meshes.quad(width, height)   # one mesh per size, so a slider move does not allocate GL buffers


def standing_mirror(tilt: float = 0.0, width: float = 2.6, height: float = 1.8, z: float = -1.4,
                    color=(0.55, 0.6, 0.65)) -> Mirror:
    """A mirror standing on the floor at z, facing +z, tilted by tilt degrees about its bottom edge (+ leans back)."""
    tilt = T.number(tilt, "tilt")
    if not -80 <= tilt <= 80:
        raise ValueError(_("tilt must be in [-80, 80] degrees, got {tilt}").format(tilt=tilt))
    model = T.translate(0, 0, z) @ T.rotate(-tilt, (1, 0, 0)) @ T.translate(0, height / 2, 0)
    material = scene.Material((*color, 1.0), ambient=0.6, specular=0.8)
    quad = scene.Object(_quad(float(width), float(height)), model, material, name="mirror")
    return Mirror.of(quad)


def facing_mirrors(half_gap: float = 1.6, width: float = 3.2, height: float = 1.8,
                   color=(0.55, 0.6, 0.65)) -> list:
    """Two upright mirrors facing each other across z = 0, at z = -half_gap (facing +z) and z = +half_gap."""
    mat = scene.Material((*color, 1.0), ambient=0.6, specular=0.8)
    a = scene.Object(_quad(float(width), float(height)), T.translate(0, height / 2, -half_gap), mat, name="mirror A")
    b = scene.Object(_quad(float(width), float(height)),
                     T.translate(0, height / 2, half_gap) @ T.rotate(180, (0, 1, 0)), mat, name="mirror B")
    return [Mirror.of(a), Mirror.of(b)]


FACING_CAMERA = scene.Camera(eye=(0.75, 1.45, 1.5), target=(-0.15, 0.45, -1.6), fovy=60)


def facing_scene() -> ReflectionScene:
    """A small room between two facing mirrors (see facing_mirrors): floor, sphere, cube, torus."""
    sc = reflection_scene(floor_size=3.2)
    sc.objects[0].model = T.translate(-0.6, 0.3, -0.6) @ T.scale(0.65)
    sc.objects[1].model = T.translate(0.45, 0.25, -0.3) @ T.rotate(30, (0, 1, 0)) @ T.scale(0.7)
    sc.objects[2].model = T.translate(-0.2, 0.3, 0.35) @ T.rotate(70, (1, 0, 0)) @ T.scale(0.6)
    sc.camera = FACING_CAMERA
    return sc


# ---------------------------------------------------------------------------------------------------------------
# The passes
# ---------------------------------------------------------------------------------------------------------------
#: The switches of a reflected frame (glfx.switches): every precaution on, the mirror reflecting half the light.
MIRROR = Switches(reflectivity=0.5)

ORDERS = ("scenario", "objects first")
STENCIL_PASS = scene.RenderState(depth_test=False, depth_write=False, color_mask=(False,) * 4, lighting=False)


def mirror_state(matrix, base: scene.RenderState | None = None, *, flip_culling=True, clip_plane=None):
    """The render state of a pass through a mirror matrix: front face chosen from the determinant, clip plane."""
    base = base or scene.RenderState(cull="BACK")
    ff = front_face_for(matrix, base.front_face) if flip_culling else base.front_face
    return base.but(front_face=ff, clip_plane=None if clip_plane is None else tuple(clip_plane))


def mirrored_lights(lights, matrix) -> list:
    """The lights carried through the mirror matrix (Light.transformed)."""
    return [light.transformed(matrix) for light in lights]


def _stencil_surface(surface):
    # no texture lookups in a pass that writes no colour (unless the texture's alpha cuts the mirror's outline)
    return [o if o.alpha_test > 0 or o.texture is None else replace(o, texture=None) for o in surface]


def _surface_with_alpha(surface, alpha):
    return [replace(o, material=replace(o.material, color=(*o.material.color[:3], alpha))) for o in surface]


def draw_reflection(renderer: scene.Renderer, objects, mirror: Mirror, camera, lights,
                    switches: Switches | None = None, *, state: scene.RenderState | None = None,
                    under: scene.Object | None = None) -> np.ndarray:
    """Steps 1 and 2: the mirror into the stencil, then the objects through the mirror matrix; returns the matrix.

    under: a floor among the objects that the eye sees from below: its reflection is its flat underside."""
    t = switches or MIRROR
    base = state or scene.RenderState(cull="BACK")
    m = mirror.matrix
    if t.stencil:
        with stencil_state.state("ALWAYS", 1, zpass="REPLACE"):
            renderer.draw(_stencil_surface(mirror.surface), camera, (), state=STENCIL_PASS,
                          label=_("1 mirror -> stencil (ALWAYS, REPLACE 1)"))
    st = mirror_state(m, base, flip_culling=t.flip_culling, clip_plane=behind(mirror.plane) if t.clip else None)
    lit = mirrored_lights(lights, m) if t.mirror_lights else list(lights)
    label = _("2 reflection through the mirror matrix") + (_(" (stencil EQUAL 1)") if t.stencil else "")
    with stencil_state.state("EQUAL", 1) if t.stencil else stencil_state.disabled():
        _draw_objects(renderer, objects, under, camera, lit, m, st, label)
    return m


def _draw_mirror(renderer, mirror: Mirror, camera, lights, t: Switches, base, front: bool) -> None:
    """Step 3: the mirror blended over its reflection; seen from behind, its opaque back (it reflects nothing)."""
    if not t.show_mirror:
        return
    with stencil_state.disabled():
        if front:
            renderer.draw(_surface_with_alpha(mirror.surface, 1.0 - t.reflectivity), camera, lights,
                          state=base.but(blend=scene.Blend("SRC_ALPHA", "ONE_MINUS_SRC_ALPHA")),
                          label=_("3 mirror blended (reflectivity {r:.2f})").format(r=t.reflectivity))
        else:
            renderer.draw(mirror.surface, camera, (), state=scene.underside_state(base),
                          label=_("3 mirror seen from behind: its back, opaque (steps 1 and 2 skipped)"))


def draw_reflected_frame(renderer: scene.Renderer, objects, mirror: Mirror, camera, lights,
                         switches: Switches | None = None, *, reflected=None, fog: scene.Fog | None = None,
                         mirror_fog: scene.Fog | None = None, background=(0.08, 0.09, 0.11, 1.0), cull="BACK",
                         between=None, order="scenario", read=True, floor: scene.Object | None = None,
                         **changes):
    """A whole reflected frame (the slides' scenario), every trick switchable dinoshade-style; the image if read.

    The tricks are ``switches`` (MIRROR by default) with ``changes`` made by name: ``stencil=False``,
    ``flip_culling=False``, ``mirror_lights=False``, ``clip=False``, ``reflectivity=``, ``show_mirror=False``,
    ``real=False`` (no real objects).

    order="objects first" draws the real objects (cut at the mirror plane) before step 1: the same pixels, since
    nothing behind a mirror can hide what stands in front of it (a GPU with early depth tests then shades less).

    With the eye behind the mirror plane (a camera under a reflecting floor), steps 1 and 2 are skipped (no
    reflection can be seen from there) and the mirror is drawn as its opaque back, scene.UNDERSIDE.
    floor: an object of ``objects`` that is a floor but not the mirror (a standing mirror's floor); seen from below
    its plane it is drawn as its opaque underside, scene.UNDERSIDE, in the reflection too.
    """
    if order not in ORDERS:
        raise ValueError(_("unknown order {order!r}; valid: {orders}").format(
            order=order, orders=', '.join(ORDERS)))
    t = (switches or MIRROR).but(**changes)
    base = scene.RenderState(cull=cull, fog=fog)
    surface_ids = {id(o) for o in mirror.surface}
    if reflected is None:
        reflected = [o for o in objects if id(o) not in surface_ids]
    rest = [o for o in objects if id(o) not in surface_ids]
    renderer.clear(background)
    front = scene.facing(mirror.plane, camera)   # behind the mirror (under the floor) no reflection can be seen
    under = floor if floor is not None and not scene.facing(Mirror.of(floor).plane, camera) else None
    if t.real and order == "objects first" and front:
        with stencil_state.disabled():
            _draw_objects(renderer, rest, under, camera, lights, None, base.but(clip_plane=mirror.plane),
                          _("0 real objects first"))
    if front:
        draw_reflection(renderer, reflected, mirror, camera, lights, t,
                        state=base.but(fog=mirror_fog if mirror_fog is not None else fog), under=under)
    _draw_mirror(renderer, mirror, camera, lights, t, base, front)
    if between is not None:
        between(renderer)
    if t.real and (order == "scenario" or not front):
        with stencil_state.disabled():
            _draw_objects(renderer, rest, under, camera, lights, None, base, _("5 real objects"))
    return renderer.read() if read else None


def draw_facing_mirrors(renderer: scene.Renderer, objects, mirrors, camera, lights, depth: int = 3, *,
                        reflectivity=0.8, fog: scene.Fog | None = None, background=(0.08, 0.09, 0.11, 1.0),
                        end_color=(0.2, 0.22, 0.25, 1.0), floor: scene.Object | None = None, read=True):
    """Mirrors facing each other, reflections of reflections to a chosen depth: stencil value k marks level k.

    Seen from behind, a mirror reflects nothing: its chain is skipped and its back drawn opaque (scene.UNDERSIDE).
    floor: the object of ``objects`` that is a floor; from below its plane, its underside is drawn in every pass.
    """
    mirrors = list(mirrors)
    if len(mirrors) != 2 or not all(isinstance(m, Mirror) for m in mirrors):
        raise ValueError(_("draw_facing_mirrors needs a list of two glfx.reflections.Mirror"))
    if isinstance(depth, bool) or not float(depth).is_integer() or not 0 <= depth <= MAX_DEPTH:
        raise ValueError(_("depth must be an integer in [0, {max_depth}], got {depth!r}").format(
            max_depth=MAX_DEPTH, depth=depth))
    depth = int(depth)
    r = MIRROR.but(reflectivity=reflectivity).reflectivity
    base = scene.RenderState(cull="BACK", fog=fog)
    under = floor if floor is not None and not scene.facing(Mirror.of(floor).plane, camera) else None
    seen = [scene.facing(m.plane, camera) for m in mirrors]
    renderer.clear(background)
    # The chain that starts with the first mirror goes last, so its levels stay in the stencil buffer afterwards.
    for first in (1, 0):
        if depth > 0 and seen[first]:
            order = [mirrors[(first + k) % 2] for k in range(depth + 1)]   # alternate: A, B, A, ...
            _draw_chain(renderer, objects, order, camera, lights, base, r, end_color, under)
    with stencil_state.disabled():
        _draw_objects(renderer, objects, under, camera, lights, None, base, "real objects")
        if depth == 0:
            renderer.draw([s for m, f in zip(mirrors, seen) if f for s in m.surface], camera, (),
                          state=base.but(color_override=end_color), label=_("mirrors (no reflection)"))
        backs = [s for m, f in zip(mirrors, seen) if not f for s in m.surface]
        if backs:
            renderer.draw(backs, camera, (), state=scene.underside_state(base), label=_("mirror backs (eye behind)"))
    return renderer.read() if read else None


def _draw_objects(renderer, objects, under, camera, lights, extra, state, label) -> None:
    """One pass of the objects; a floor seen from below (under) is drawn as its flat, unculled underside."""
    if under is None:
        renderer.draw(objects, camera, lights, extra=extra, state=state, label=label)
        return
    renderer.draw([o for o in objects if o is not under], camera, lights, extra=extra, state=state, label=label)
    renderer.draw([under], camera, (), extra=extra, state=scene.underside_state(state),
                  label=label + _(", floor below"))


def _draw_chain(renderer, objects, order, camera, lights, base, r, end_color, under) -> None:
    """The levels seen through order[0], then order[1] in it, ...: mark level k in the stencil, draw it there."""
    depth = len(order) - 1
    stencil_state.clear(renderer.target, 0)
    path = [np.eye(4)]   # P_0 = I, P_k = P_(k-1) @ M(mirror of level k)
    for k in range(1, depth + 1):
        prev, mir = path[-1], order[k - 1]
        # mark level k: the k-th (virtual) mirror, seen where level k-1 shows and nothing is in front of it
        mark = STENCIL_PASS.but(depth_test=True, depth_func="LEQUAL", cull="BACK", front_face=front_face_for(prev))
        with stencil_state.state("EQUAL", k - 1, zpass="INCR"):
            renderer.draw(mir.surface, camera, (), extra=prev, state=mark, label=_("mark level {k}").format(k=k))
        pk = prev @ mir.matrix
        path.append(pk)
        st = base.but(front_face=front_face_for(pk), clip_plane=behind(mir.plane, prev))
        with stencil_state.state("EQUAL", k):
            _draw_objects(renderer, objects, under, camera, mirrored_lights(lights, pk), pk, st,
                          _("level {k}").format(k=k))
    # the end of the recursion: the deepest virtual mirror, opaque
    with stencil_state.state("EQUAL", depth):
        renderer.draw(order[depth].surface, camera, (), extra=path[-1],
                      state=base.but(front_face=front_face_for(path[-1]), color_override=end_color),
                      label=_("end of recursion (level {level} not drawn)").format(level=depth + 1))
    # the glass of every level, deepest first, over what it reflects
    blend = scene.Blend("SRC_ALPHA", "ONE_MINUS_SRC_ALPHA")
    for k in range(depth, 0, -1):
        with stencil_state.state("LEQUAL", k):   # where k <= stencil: level k and deeper
            renderer.draw(_surface_with_alpha(order[k - 1].surface, 1.0 - r), camera,
                          mirrored_lights(lights, path[k - 1]), extra=path[k - 1],
                          state=base.but(front_face=front_face_for(path[k - 1]), blend=blend),
                          label=_("glass of level {k}").format(k=k))


# ---------------------------------------------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------------------------------------------
FOG_CHOICES = ("off", "eye-plane", "radial (path length)")
FOG_COLOR = (0.72, 0.76, 0.82)


def _no_fog(values) -> dict:
    return {"fog_density": _("there is no fog: choose a fog first")} if values.get("fog", "off") == "off" else {}


def _fog(choice, density, color=FOG_COLOR):
    if choice not in FOG_CHOICES:
        raise ValueError(_("unknown fog choice {choice!r}; valid: {fog_choices}").format(
            choice=choice, fog_choices=', '.join(FOG_CHOICES)))
    if choice == "off":
        return None
    return scene.Fog("exp", (*color, 1.0), density=density, coordinate="eye" if choice == "eye-plane" else "radial")


class FloorFigure(RendererFigure):
    """The chapter's main figure: a reflecting floor, every trick a switch, a torus that sinks into it, fog."""

    title = "Planar reflection: mirror pass, stencil, blend"
    main = "reflectivity"

    def __init__(self, size=(512, 512)):
        super().__init__(size)
        self.scene = reflection_scene()
        self.camera = self.scene.camera
        self._models = {id(o): o.model.copy() for o in self.scene.everything}
        # each object's lowest point above the floor (the mirror, y = 0), as modelled
        self._lowest = [float(T.apply(o.model, o.mesh.positions.astype(np.float64))[:, 1].min())
                        for o in self.scene.objects]

    def crosses_mirror(self, sink=0.0) -> bool:
        """Does any object reach behind the mirror (below the floor) with the torus sunk by sink? Only then does
        the clip plane cut anything."""
        return min(-float(sink) if i == 2 else y for i, y in enumerate(self._lowest)) < 0.0

    @staticmethod
    def controls() -> list:
        """Reflectivity, one switch per trick, the sinking torus, the mirror's size, fog. (The drawing order is no
        control: both orders give the same pixels, render(order="objects first") draws the other.)"""
        return [V.slider("reflectivity", 0.0, 1.0, 0.5, 0.01),
                V.toggle("flip_culling", True, "flip culling (glFrontFace(GL_CW))"),
                V.toggle("mirror_lights", True, "mirror the lights"),
                V.toggle("clip", True, "clip below the mirror (gl_ClipDistance)"),
                V.toggle("stencil", True, "limit to the mirror (stencil)"),
                V.slider("sink", -0.2, 0.6, 0.2, 0.01, "torus sinks into the floor by"),
                V.slider("mirror_size", 0.8, 3.0, 3.0, 0.05, "mirror size"),
                V.choice("fog", FOG_CHOICES, "off"),
                V.slider("fog_density", 0.0, 0.5, 0.12, 0.01, "fog density (GL_EXP)")]

    def disabled(self, **values) -> dict:
        """The controls these values make irrelevant, with the reason: the fog density when there is no fog, the
        clip plane while nothing crosses the mirror (the torus not sunk into the floor)."""
        off = _no_fog(values)
        if not self.crosses_mirror(values.get("sink", 0.0)):
            off["clip"] = _("nothing crosses the mirror: sink the torus into the floor to see what clipping removes")
        return off

    @V.checked
    def render(self, flip_culling=True, mirror_lights=True, clip=True, stencil=True, reflectivity=0.5, sink=0.2,
               mirror_size=3.0, fog="off", fog_density=0.12, order="scenario", camera=None) -> np.ndarray:
        """One reflected frame (the slides' scenario) with these switches."""
        if not 0.5 <= float(mirror_size) <= 8:
            raise ValueError(_("mirror_size must be in [0.5, 8], got {mirror_size}").format(
                mirror_size=mirror_size))
        sc = self.scene
        sinking = sc.objects[2]   # the torus, its lowest point sink below the floor (0: resting on it)
        sinking.model = T.translate(0, -float(sink) - self._lowest[2], 0) @ self._models[id(sinking)]
        s = float(mirror_size) / 3.0
        sc.floor.model = T.scale(s, 1.0, s) @ self._models[id(sc.floor)]
        f = _fog(fog, fog_density)
        bg = f.color if f is not None else sc.background
        return draw_reflected_frame(self.renderer, sc.everything, Mirror.of(sc.floor), camera or sc.camera,
                                    sc.lights, flip_culling=flip_culling, mirror_lights=mirror_lights, clip=clip,
                                    stencil=stencil, reflectivity=reflectivity, fog=f, background=bg,
                                    order=order)


TILTED_CAMERA = scene.Camera.orbit(-28, 16, 5.2, (0, 0.6, -0.4))


def tilted_scene() -> ReflectionScene:
    """The reflection scene with the cube pushed halfway through the standing mirror (z = -1.4): whatever the
    tilt, part of it lies behind the mirror plane, so the clip toggle has something to cut."""
    sc = reflection_scene()
    sc.objects[1].model = T.translate(0.35, 0.45, -1.6) @ T.rotate(30, (0, 1, 0)) @ T.rotate(20, (1, 0, 0))
    return sc


class TiltedFigure(RendererFigure):
    """A mirror standing behind the objects, tilted by a slider: the mirror matrix of any plane."""

    title = "A tilted mirror (any plane)"
    main = "tilt"
    camera = TILTED_CAMERA
    make_scene = staticmethod(tilted_scene)

    @staticmethod
    def controls() -> list:
        """The tilt, the reflectivity, one switch per trick."""
        return [V.slider("tilt", -40.0, 40.0, -10.0, 0.5, "tilt (degrees, + leans back)"),
                V.slider("reflectivity", 0.0, 1.0, 0.75, 0.01),
                V.toggle("flip_culling", True, "flip culling from det(M)"),
                V.toggle("mirror_lights", True, "mirror the lights"),
                V.toggle("clip", True, "clip at the mirror"),
                V.toggle("stencil", True, "limit to the mirror (stencil)")]

    @V.checked
    def render(self, tilt=0.0, reflectivity=0.75, flip_culling=True, mirror_lights=True, clip=True, stencil=True,
               camera=None) -> np.ndarray:
        """One frame with the standing mirror tilted by tilt degrees."""
        sc, mirror = self.scene, standing_mirror(tilt)
        return draw_reflected_frame(self.renderer, [*sc.everything, *mirror.surface], mirror,
                                    camera or TILTED_CAMERA, sc.lights, flip_culling=flip_culling,
                                    mirror_lights=mirror_lights, clip=clip, stencil=stencil,
                                    reflectivity=reflectivity, background=sc.background, floor=sc.floor)


class FacingFigure(RendererFigure):
    """Two facing mirrors: reflections of reflections to a chosen depth."""

    title = "Two facing mirrors"
    main = "depth"
    camera = FACING_CAMERA
    make_scene = staticmethod(facing_scene)

    def __init__(self, size=(512, 512)):
        super().__init__(size)
        self.mirrors = facing_mirrors()

    @staticmethod
    def controls() -> list:
        """The recursion depth, the reflectivity, fog."""
        return [V.int_slider("depth", 0, 6, 3, 1, "recursion depth"),
                V.slider("reflectivity", 0.0, 1.0, 0.85, 0.01),
                V.choice("fog", FOG_CHOICES, "off"),
                V.slider("fog_density", 0.0, 0.4, 0.1, 0.01, "fog density (GL_EXP)")]

    @staticmethod
    def disabled(**values) -> dict:
        """The controls these values make irrelevant: fog density without fog, reflectivity at depth 0 (no glass)."""
        off = _no_fog(values)
        if values.get("depth", 3) == 0:
            off["reflectivity"] = _("at depth 0 nothing is reflected: the mirrors are drawn flat, with no glass")
        return off

    @V.checked
    def render(self, depth=3, reflectivity=0.85, fog="off", fog_density=0.1, camera=None) -> np.ndarray:
        """One frame with the mirrors reflecting each other depth times."""
        f = _fog(fog, fog_density)
        bg = f.color if f is not None else self.scene.background
        return draw_facing_mirrors(self.renderer, self.scene.everything, self.mirrors, camera or FACING_CAMERA,
                                   self.scene.lights, depth=depth, reflectivity=reflectivity, fog=f, background=bg,
                                   floor=self.scene.floor)
