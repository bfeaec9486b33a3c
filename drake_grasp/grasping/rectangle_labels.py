"""Grasp rectangles labelled from geometry: what the grasp-rectangle dataset's cpos/cneg files say (the labels may
use the simulator's truth; the model never does).

A top-down parallel grasp seen from above is a centre, a closing direction u (the fingers close along it), an
opening and the jaws' width across u. Everything is decided on the bench's top view, in the bench top frame T:

* an object's **footprint** is the union of its collision primitives' silhouettes seen from above
  (:func:`footprint`; boxes, cylinders, spheres, capsules and ellipsoids, read from the plant at their poses);
* a candidate centre c and closing direction u give the **chord**: the grasp axis (the line through c along u)
  within the footprint, the piece through c (none: ``off the object``). The fingers' faces are as wide as the jaw:
  closing, they first touch the object's extremes along u within the band they sweep, the **contacts**. The
  gripper opens to that band's extent, centred on the chord's midpoint, plus ``clearance`` each side. The
  rectangle: centre the chord's midpoint, theta u, opening that, jaw the fingers' width;
* the grasp is **positive** when: the opening fits the gripper (``max_opening``); at each contact the object's
  surface normal (from the footprint's boundary: a corner, a tangent point or a face square to u inside the finger's
  face presses along u; at the band's edge, the object's edge there) turns less than the friction cone's
  half-angle atan(mu) from u; the object within the band, at its narrowest within the cone's turn of u (squeezed,
  a bar taken aslant turns square to the fingers), is wider than the gripper closes (``min_opening``) by
  ``squeeze``; each finger (``finger_thickness`` along u, ``jaw`` across it, beyond the
  opening) comes down outside the object and clear of every neighbour's footprint (by ``neighbour_margin``), and
  no neighbour lies between the jaws; and the object stands tall enough above the fingertips for the pads to hold
  it. Anything else is **negative**, with its reason: ``too wide``, ``too thin``, ``finger on the object``, ``on
  a neighbour``, ``friction``, ``too flat`` or ``off the object``.

:func:`label_scene` samples candidates on every object, keeps well-spread positives, and near-miss negatives
(a positive turned away from its angle, a centre beside the object, the sampled failures of each reason) that
match no positive under the rectangle metric; :func:`to_rectangle` projects one into the image with the camera.
mu is Drake's combination of the pads' friction (``PAD_FRICTION``) and the objects' (``FRICTION``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from pydrake.geometry import Box, Capsule, Cylinder, Ellipsoid, SceneGraphInspector, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Body
from shapely import affinity
from shapely.geometry import LineString, MultiPoint, Point, Polygon
from shapely.geometry.base import BaseGeometry

from drake_grasp.assets.objects import FRICTION
from drake_grasp.assets.robots import ARM5_GRIPPER, PAD_FRICTION
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.rectangles import GraspRectangle, angle_difference, matches

POSITIVE = "antipodal"
REASONS = ("too wide", "too thin", "finger on the object", "on a neighbour", "friction", "too flat", "off the object")
_CIRCLE = 32  # vertices of a round silhouette
_CLOSE = 5e-4  # m: notches of a footprint narrower than this are closed
_BAND = 0.08  # m each side of a candidate centre where its chord is looked for
_AREA = 1e-8  # m^2 (0.01 mm^2): less than this is no overlap
_TOUCH = 1e-6  # m: this close to a finger's first touch or to the band's edge is on it


def combined_friction(a: float, b: float) -> float:
    """Drake's friction coefficient of a contact between materials of coefficients ``a`` and ``b``."""
    return 2 * a * b / (a + b)


@dataclass(frozen=True)
class Gripper:
    """The parallel gripper as the labels see it (metres)."""

    min_opening: float
    max_opening: float
    finger_thickness: float  # along the closing direction
    jaw: float  # the fingers' width across it
    friction: float  # mu at the pads
    clearance: float = 0.002  # between each open finger and the object
    squeeze: float = 0.001  # the chord is wider than the gripper closes by this at least, to be held
    neighbour_margin: float = 0.002  # between a finger (or the space between the jaws) and another object
    fingertip_height: float = 0.003  # above the bench, where the fingertips stop
    min_contact: float = 0.003  # of the object above the fingertips, for the pads to hold it

    @property
    def cone(self) -> float:
        """The friction cone's half-angle, rad."""
        return float(np.arctan(self.friction))


ARM5 = Gripper(min_opening=2 * ARM5_GRIPPER["min_half_opening"], max_opening=2 * ARM5_GRIPPER["max_half_opening"],
               finger_thickness=ARM5_GRIPPER["finger_thickness"], jaw=ARM5_GRIPPER["finger_height"],
               friction=combined_friction(PAD_FRICTION, FRICTION))


# ------------------------------------------------------------------------------------------------- geometry
@dataclass(frozen=True)
class Solid:
    """A collision primitive at ``X_BG`` in its body's frame: ``kind`` box (size), cylinder (radius, length),
    sphere (radius), capsule (radius, length) or ellipsoid (radii), Drake's conventions (z the axis)."""

    kind: str
    size: tuple[float, ...]
    X_BG: RigidTransform


def body_solids(plant: MultibodyPlant, inspector: SceneGraphInspector, body: Body) -> list[Solid]:
    """The collision primitives of ``body`` as the plant holds them."""
    solids = []
    for geometry in plant.GetCollisionGeometriesForBody(body):
        shape = inspector.GetShape(geometry)
        if isinstance(shape, Box):
            kind, size = "box", (shape.width(), shape.depth(), shape.height())
        elif isinstance(shape, Cylinder):
            kind, size = "cylinder", (shape.radius(), shape.length())
        elif isinstance(shape, Sphere):
            kind, size = "sphere", (shape.radius(),)
        elif isinstance(shape, Capsule):
            kind, size = "capsule", (shape.radius(), shape.length())
        elif isinstance(shape, Ellipsoid):
            kind, size = "ellipsoid", (shape.a(), shape.b(), shape.c())
        else:
            raise ValueError(f"{body.scoped_name()}: a {type(shape).__name__} has no top view here "
                             "(boxes, cylinders, spheres, capsules and ellipsoids do)")
        solids.append(Solid(kind, tuple(float(s) for s in size), inspector.GetPoseInFrame(geometry)))
    return solids


def support(solids: Sequence[Solid], X_TB: RigidTransform, direction: np.ndarray) -> float:
    """max over the solids (body at ``X_TB``) of d . p, d the unit ``direction`` in T."""
    d = np.asarray(direction, float)
    best = -np.inf
    for solid in solids:
        X_TG = X_TB @ solid.X_BG
        d_G = X_TG.rotation().inverse() @ d
        reach = float(d @ X_TG.translation())
        if solid.kind == "box":
            reach += float(np.abs(d_G) @ np.asarray(solid.size)) / 2
        elif solid.kind in ("cylinder", "capsule"):
            r, length = solid.size
            axial = abs(d_G[2])
            reach += length / 2 * axial + (r if solid.kind == "capsule" else r * np.sqrt(max(0.0, 1 - axial ** 2)))
        elif solid.kind == "sphere":
            reach += solid.size[0]
        else:
            reach += float(np.linalg.norm(np.asarray(solid.size) * d_G))
        best = max(best, reach)
    return best


def rest_height(solids: Sequence[Solid], R_TB: RigidTransform) -> float:
    """How high the body's origin is when, turned by ``R_TB`` (the translation ignored), its lowest point is on the
    bench top (z = 0 of T)."""
    return support(solids, RigidTransform(R_TB.rotation()), np.array([0.0, 0.0, -1.0]))


def _silhouette(solid: Solid, X_TB: RigidTransform) -> BaseGeometry:
    X_TG = X_TB @ solid.X_BG
    R, p = X_TG.rotation().matrix(), X_TG.translation()
    if solid.kind == "box":
        half = np.asarray(solid.size) / 2
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        return MultiPoint((corners @ R.T + p)[:, :2]).convex_hull
    if solid.kind == "sphere":
        return Point(p[:2]).buffer(solid.size[0], quad_segs=_CIRCLE // 4)
    if solid.kind == "capsule":
        r, length = solid.size
        ends = p + np.outer([-length / 2, length / 2], R[:, 2])
        return LineString(ends[:, :2]).buffer(r, quad_segs=_CIRCLE // 4)
    if solid.kind == "cylinder":
        r, length = solid.size
        a = np.linspace(0, 2 * np.pi, _CIRCLE, endpoint=False)
        rim = np.column_stack([r * np.cos(a), r * np.sin(a), np.zeros_like(a)])
        ends = np.vstack([rim + [0, 0, -length / 2], rim + [0, 0, length / 2]])
        return MultiPoint((ends @ R.T + p)[:, :2]).convex_hull
    # An ellipsoid {x: x' A^-1 x <= 1}, A = R diag(r^2) R', seen from above is the ellipse of A's xy block.
    A = R @ np.diag(np.square(solid.size)) @ R.T
    L = np.linalg.cholesky(A[:2, :2])
    a = np.linspace(0, 2 * np.pi, _CIRCLE, endpoint=False)
    return Polygon(p[:2] + np.column_stack([np.cos(a), np.sin(a)]) @ L.T)


def footprint(solids: Sequence[Solid], X_TB: RigidTransform) -> BaseGeometry:
    """The body's footprint on T's xy plane at ``X_TB``: the union of its primitives' silhouettes, its notches
    under half a millimetre closed (where boxes meet at an angle)."""
    union = shapely.union_all([_silhouette(s, X_TB) for s in solids])
    return union.buffer(_CLOSE, join_style="mitre").buffer(-_CLOSE, join_style="mitre").simplify(_CLOSE / 5)


def placed(shape: BaseGeometry, yaw: float, xy: Sequence[float]) -> BaseGeometry:
    """A footprint turned by ``yaw`` about T's origin, then moved to ``xy``."""
    c, s = np.cos(yaw), np.sin(yaw)
    return affinity.affine_transform(shape, [c, -s, s, c, float(xy[0]), float(xy[1])])


# -------------------------------------------------------------------------------------------------- grasps
@dataclass(frozen=True)
class Item:
    """An object as the labels see it, in T: its footprint, its top's height and its centre of mass."""

    name: str
    footprint: BaseGeometry
    height: float
    com: tuple[float, float]


@dataclass(frozen=True)
class Grasp:
    """A labelled grasp of ``object`` in T (metres, rad): its rectangle and whether it holds (``reason``)."""

    object: str
    centre: tuple[float, float]
    angle: float  # of the closing direction from T's x axis
    opening: float
    jaw: float
    height: float  # of the rectangle above the bench: the object's top
    reason: str  # POSITIVE or one of REASONS

    @property
    def positive(self) -> bool:
        return self.reason == POSITIVE

    def metric(self) -> GraspRectangle:
        """The rectangle in T's xy (metres), for the rectangle metric between labels."""
        return GraspRectangle(self.centre[0], -self.centre[1], self.angle, self.opening, self.jaw)

    def corners(self) -> np.ndarray:
        """4x3 corners in T, in Cornell's order (p0 -> p1 along the opening, p1 -> p2 along a jaw)."""
        u = np.array([np.cos(self.angle), np.sin(self.angle), 0.0])
        v = np.array([-u[1], u[0], 0.0])
        c = np.array([*self.centre, self.height])
        w, j = self.opening / 2, self.jaw / 2
        return np.array([c - w * u - j * v, c + w * u - j * v, c + w * u + j * v, c - w * u + j * v])


def _turn(edge: np.ndarray, side: int) -> float:
    """The signed angle (rad, counter-clockwise) from the closing direction's outward sense at a contact (``side``
    -1: -u, the finger at t < 0; +1: +u) to the outward normal of a boundary ``edge`` (dt, ds) there."""
    dt, ds = edge
    n_t, n_s = (ds, -dt) if ds * side >= 0 else (-ds, dt)
    return float(np.arctan2(side * n_s, side * n_t))


def _contact_turn(ring: np.ndarray, side: int, half_jaw: float) -> float:
    """How the object's surface turns from a finger's face where the finger first touches it: at the extreme of
    ``ring`` (the object within the fingers' band, grasp coordinates, not closed) on ``side``. A contact inside the
    face (a corner, a round thing's tangent point, a face square to it) presses along the face's normal: 0; one at
    the band's edge meets the object's edge there, whose turn this is (the least of the edges met)."""
    t = ring[:, 0] * side
    at = np.flatnonzero(t > t.max() - _TOUCH)
    if (np.abs(ring[at, 1]) < half_jaw - _TOUCH).any():
        return 0.0
    n = len(ring)
    turns = [_turn(ring[j] - ring[i], side) for i in at for j in ((i - 1) % n, (i + 1) % n)
             if abs(ring[j, 1]) < half_jaw - _TOUCH or np.sign(ring[j, 1]) != np.sign(ring[i, 1])]
    return min(turns, key=abs) if turns else 0.0


def _least_width(ring: np.ndarray, turn: float) -> float:
    """The narrowest width of the object within the band (``ring``, grasp coordinates) along the directions within
    ``turn`` of the closing direction: squeezed, an object turns so far at most until a face is square to the
    fingers (a bar taken aslant does)."""
    angles = np.linspace(-turn, turn, 19)
    return float(np.ptp(ring @ np.array([np.cos(angles), np.sin(angles)]), axis=0).min())


def evaluate(item: Item, others: Sequence[Item], centre: Sequence[float], angle: float, gripper: Gripper = ARM5,
             neighbours: BaseGeometry | None = None) -> Grasp:
    """The grasp of ``item`` about ``centre`` (T, m) closing along ``angle``: where the fingers would close and
    whether it holds. ``neighbours``: the others' footprints grown by the margin, when already made."""
    cx, cy = float(centre[0]), float(centre[1])
    ca, sa = np.cos(angle), np.sin(angle)
    h, th = gripper.jaw / 2, gripper.finger_thickness
    # Grasp coordinates: t along the closing direction u, s across it, from the centre.
    local = affinity.affine_transform(item.footprint, [ca, sa, -sa, ca, -(ca * cx + sa * cy), sa * cx - ca * cy])

    def grasp(t_mid: float, opening: float, reason: str) -> Grasp:
        return Grasp(item.name, (cx + ca * t_mid, cy + sa * t_mid), float(angle), float(opening), gripper.jaw,
                     item.height, reason)

    origin = Point(0.0, 0.0)
    axis = local.intersection(LineString([(-_BAND, 0.0), (_BAND, 0.0)]))
    chord = next((g for g in getattr(axis, "geoms", [axis]) if not g.is_empty and g.distance(origin) < 1e-9), None)
    # The fingers, as wide as the jaw, first touch the widest part of the object within their band.
    band = shapely.clip_by_rect(local, -_BAND, -h, _BAND, h)
    part = None if chord is None or chord.length == 0 else next(
        (g for g in getattr(band, "geoms", [band]) if g.geom_type == "Polygon" and g.intersects(chord)), None)
    if part is None:
        return grasp(0.0, 0.75 * gripper.max_opening, "off the object")
    ta, _, tb, _ = chord.bounds
    t_mid = (ta + tb) / 2
    t0, _, t1, _ = part.bounds
    opening = 2 * max(t_mid - t0, t1 - t_mid) + 2 * gripper.clearance
    if opening > gripper.max_opening:
        return grasp(t_mid, gripper.max_opening, "too wide")
    ring = np.asarray(part.exterior.coords)[:-1]
    turns = _contact_turn(ring, -1, h), _contact_turn(ring, 1, h)
    if _least_width(ring, gripper.cone) < gripper.min_opening + gripper.squeeze:
        return grasp(t_mid, opening, "too thin")
    lo, hi = t_mid - opening / 2, t_mid + opening / 2
    beside = (shapely.clip_by_rect(local, lo - th, -h, lo, h).area + shapely.clip_by_rect(local, hi, -h, hi + th, h).area
              + shapely.clip_by_rect(local, lo, -h, hi, h).area - part.area)
    if beside > _AREA:
        return grasp(t_mid, opening, "finger on the object")
    if neighbours is None and others:
        neighbours = shapely.union_all([o.footprint for o in others]).buffer(gripper.neighbour_margin)
    if neighbours is not None:
        hand = affinity.affine_transform(shapely.box(lo - th, -h, hi + th, h), [ca, -sa, sa, ca, cx, cy])
        if neighbours.intersects(hand):
            return grasp(t_mid, opening, "on a neighbour")
    if max(abs(turns[0]), abs(turns[1])) > gripper.cone:
        return grasp(t_mid, opening, "friction")
    if item.height < gripper.fingertip_height + gripper.min_contact:
        return grasp(t_mid, opening, "too flat")
    return grasp(t_mid, opening, POSITIVE)


def _inside(shape: BaseGeometry, n: int, rng: np.random.Generator) -> np.ndarray:
    """n points drawn uniformly inside ``shape`` (n x 2; fewer only if the shape is a sliver)."""
    x0, y0, x1, y1 = shape.bounds
    points = np.empty((0, 2))
    for _ in range(8):
        xy = rng.uniform([x0, y0], [x1, y1], size=(4 * n, 2))
        points = np.vstack([points, xy[shapely.contains_xy(shape, xy[:, 0], xy[:, 1])]])
        if len(points) >= n:
            break
    return points[:n]


def _axis(shape: BaseGeometry) -> float:
    """The direction of the footprint's long side (its minimum rotated rectangle), rad."""
    corners = np.asarray(shape.minimum_rotated_rectangle.exterior.coords)
    edges = np.diff(corners[:3], axis=0)
    longest = edges[np.argmax(np.linalg.norm(edges, axis=1))]
    return float(np.arctan2(longest[1], longest[0]))


def _distinct(kept: Sequence[Grasp], grasp: Grasp, min_distance: float, min_angle: float) -> bool:
    return all(np.hypot(grasp.centre[0] - k.centre[0], grasp.centre[1] - k.centre[1]) >= min_distance
               or angle_difference(grasp.angle, k.angle) >= min_angle for k in kept)


def label_item(item: Item, others: Sequence[Item], rng: np.random.Generator, gripper: Gripper = ARM5, *,
               candidates: int = 72, positives: int = 6, negatives: int = 4) -> list[Grasp]:
    """Up to ``positives`` well-spread positive grasps of ``item`` and ``negatives`` near misses of as many reasons
    as turn up, none of which matches a positive under the rectangle metric."""
    neighbours = (shapely.union_all([o.footprint for o in others]).buffer(gripper.neighbour_margin) if others
                  else None)
    axis = _axis(item.footprint)
    centres = _inside(item.footprint, candidates, rng)
    # Half the angles along or across the footprint's long side (a little off), half anywhere.
    angles = np.where(np.arange(len(centres)) % 2 == 0, axis + np.pi / 2 * rng.integers(0, 2, len(centres))
                      + rng.normal(0.0, np.radians(5.0), len(centres)), rng.uniform(0, np.pi, len(centres)))
    tried = [evaluate(item, others, c, a, gripper, neighbours) for c, a in zip(centres, angles)]
    good = sorted((g for g in tried if g.positive), key=lambda g: abs(
        -np.sin(g.angle) * (item.com[0] - g.centre[0]) + np.cos(g.angle) * (item.com[1] - g.centre[1])))
    kept: list[Grasp] = []
    for g in good:
        if len(kept) < positives and _distinct(kept, g, 0.006, np.radians(20.0)):
            kept.append(g)
    # Near misses: a positive turned 45-90 deg, a centre beside the object, then the sampled failures.
    misses = [evaluate(item, others, g.centre, g.angle + rng.choice([-1, 1]) * rng.uniform(np.pi / 4, np.pi / 2),
                       gripper, neighbours) for g in kept[:2]]
    ring = item.footprint.buffer(rng.uniform(gripper.clearance + gripper.finger_thickness, 0.025)).exterior
    beside = ring.interpolate(rng.uniform() * ring.length)
    misses.append(evaluate(item, others, (beside.x, beside.y), rng.uniform(0, np.pi), gripper, neighbours))
    misses += [g for g in tried if not g.positive]
    truths = [g.metric() for g in kept]
    chosen: list[Grasp] = []
    by_reason = {reason: [g for g in misses if g.reason == reason] for reason in REASONS}
    while len(chosen) < negatives and any(by_reason.values()):
        for reason in REASONS:
            while by_reason[reason] and len(chosen) < negatives:
                g = by_reason[reason].pop(0)
                if not any(matches(g.metric(), t) for t in truths) and _distinct(chosen, g, 0.008, np.radians(30.0)):
                    chosen.append(g)
                    break
    return kept + chosen


def label_scene(items: Sequence[Item], rng: np.random.Generator, gripper: Gripper = ARM5, **options: int
                ) -> list[Grasp]:
    """:func:`label_item` of every object among the others."""
    return [g for i, item in enumerate(items)
            for g in label_item(item, [o for j, o in enumerate(items) if j != i], rng, gripper, **options)]


def to_rectangle(grasp: Grasp, camera: CameraModel, X_WT: RigidTransform) -> GraspRectangle:
    """The grasp's rectangle in ``camera``'s image (pixels), its corners seen at the object's top."""
    uv, _ = camera.project((X_WT.multiply(grasp.corners().T)).T)
    return GraspRectangle.from_corners(uv)
