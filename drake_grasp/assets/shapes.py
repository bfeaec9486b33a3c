"""Procedural graspable shapes for the grasp-rectangle dataset: a shape is a pure function of (seed, index).

Each generated shape is one rigid body built from Drake primitives (boxes, cylinders, spheres, capsules,
ellipsoids) with its body frame B at the centre of its footprint on the bench, z up, resting as built (the
lowest point of every primitive that touches the bench at z = 0), so its rest pose on the bench is a yaw and a
translation. Ten families take turns by index (``index % 10``): box/bar, lying cylinder (marker- or glue-stick-
like, sometimes capped), standing disc (bottle-cap- or tape-like, sometimes with a knob), lying capsule, flat
ellipsoid, screwdriver (handle, optional ferrule, thin shaft), T and L of two bars, a ring of boxes (tape-like)
and a dumbbell (a rod between two balls). Sizes are drawn so that most shapes have a part 10-36 mm across (the
arm5 gripper opens 10-42 mm) but not all: some are too wide everywhere, some have parts thinner than the gripper
closes (shafts, rods, ring walls), which is what the dataset's negative rectangles are for. Masses follow a
drawn density and stay within the arm's 0.1 kg payload.

Shipped objects (the grasp-rectangle paper's five) join a dataset by name (:func:`shipped`), from their SDF models;
their geometry is read from the plant, never restated here.
"""

from __future__ import annotations

import colorsys
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np

from drake_grasp.assets.objects import FRICTION, OBJECT_CONTACT
from drake_grasp.assets.sdf import (
    Box,
    Capsule,
    Cylinder,
    Ellipsoid,
    Hydroelastic,
    Link,
    Model,
    Pose,
    Rgba,
    Shape,
    Sphere,
)
from drake_grasp.errors import UserError

DEFAULT_COUNT = 240  # generated shapes in a dataset unless told otherwise
MAX_MASS = 0.1  # kg: the arm5's payload
MIN_MASS = 0.003  # kg
DENSITY = (300.0, 1200.0)  # kg/m^3: foam and wood to plastics
FAMILIES = ("box", "cylinder", "disc", "capsule", "ellipsoid", "screwdriver", "tee", "ell", "ring", "dumbbell")
STEEL: Rgba = (0.72, 0.73, 0.76, 1.0)
_SALT = 91_357  # keeps shape streams apart from other uses of (seed, index)


Primitive = Box | Cylinder | Sphere | Capsule | Ellipsoid


@dataclass(frozen=True)
class Part:
    """One primitive of a shape at ``pose`` in its body frame B."""

    name: str
    geometry: Primitive
    pose: Pose
    rgba: Rgba


@dataclass(frozen=True)
class ShapeSpec:
    """A graspable object of the dataset: generated (``parts``, resting on the bench as built) or shipped (``file``,
    a package:// URL; how it rests is its pipeline's knowledge)."""

    name: str  # the model instance name, unique in a dataset
    family: str
    parts: tuple[Part, ...] = ()
    mass: float = 0.0
    file: str | None = None

    def model(self) -> Model:
        """The SDFormat model of a generated shape: one link ``body``."""
        if self.file is not None:
            raise ValueError(f"{self.name} is a shipped model ({self.file})")
        shapes = [Shape(p.name, p.geometry, p.pose, p.rgba, friction=FRICTION, hydroelastic=_contact(p.geometry))
                  for p in self.parts]
        return Model(self.name, links=[Link("body", self.mass, shapes)],
                     comment=f"Generated {self.family}: body frame at the footprint centre on the bench, z up.")

    def sdf(self) -> str:
        return self.model().xml()


def shipped(names: Sequence[str]) -> list[ShapeSpec]:
    """Shipped objects by name, from their models (``package://drake_grasp/objects/<name>.sdf``)."""
    return [ShapeSpec(name, "shipped", file=f"package://drake_grasp/objects/{name}.sdf") for name in names]


def dataset_shapes(seed: int, count: int = DEFAULT_COUNT, extra: Sequence[str] = (),
                   families: Sequence[str] = FAMILIES) -> list[ShapeSpec]:
    """``count`` generated shapes of ``seed`` of ``families`` (the first ``count`` indices whose family,
    ``FAMILIES[index % 10]``, is one of them), then the shipped objects ``extra``."""
    unknown = sorted(set(families) - set(FAMILIES))
    if unknown or not families:
        raise UserError(f"--families: unknown shape family '{unknown[0]}' (known: {', '.join(FAMILIES)})" if unknown
                        else "--families: no family given")
    indices = [k for k in range(count * len(FAMILIES)) if FAMILIES[k % len(FAMILIES)] in families][:count]
    return [generate(seed, k) for k in indices] + shipped(extra)


def _contact(geometry: Primitive) -> Hydroelastic:
    """Rigid hydroelastic, its mesh fine enough for small round parts (a 5 mm hint would make a 4 mm rod a
    triangular prism)."""
    radius = {Cylinder: lambda g: g.radius, Capsule: lambda g: g.radius, Sphere: lambda g: g.radius,
              Ellipsoid: lambda g: min(g.radii)}.get(type(geometry))
    if radius is None:
        return OBJECT_CONTACT
    return Hydroelastic(resolution_hint=float(min(OBJECT_CONTACT.resolution_hint, max(0.001, radius(geometry) / 2))))


def _colour(rng: np.random.Generator) -> Rgba:
    r, g, b = colorsys.hsv_to_rgb(rng.uniform(), rng.uniform(0.35, 0.95), rng.uniform(0.3, 0.95))
    return (round(r, 3), round(g, 3), round(b, 3), 1.0)


def _along_x(x: float, z: float) -> Pose:
    """A z-axis primitive turned onto x, centred at (x, 0, z)."""
    return (x, 0.0, z, 0.0, math.pi / 2, 0.0)


def _at(x: float = 0.0, y: float = 0.0, z: float = 0.0, yaw: float = 0.0) -> Pose:
    return (x, y, z, 0.0, 0.0, yaw)


def _box(rng: np.random.Generator) -> list[Part]:
    length, width = rng.uniform(0.02, 0.11), rng.uniform(0.008, 0.04)
    height = rng.uniform(0.008, min(0.035, max(width, 0.012)))
    return [Part("block", Box((length, width, height)), _at(z=height / 2), _colour(rng))]


def _cylinder(rng: np.random.Generator) -> list[Part]:
    radius, length = rng.uniform(0.004, 0.02), rng.uniform(0.04, 0.12)
    if rng.uniform() < 0.5:
        return [Part("barrel", Cylinder(radius, length), _along_x(0.0, radius), _colour(rng))]
    cap_length = rng.uniform(0.15, 0.4) * length
    cap_radius = radius + rng.uniform(0.0, 0.001)
    x0 = -length / 2
    return [Part("barrel", Cylinder(radius, length - cap_length), _along_x(x0 + (length - cap_length) / 2, cap_radius),
                 _colour(rng)),
            Part("cap", Cylinder(cap_radius, cap_length), _along_x(length / 2 - cap_length / 2, cap_radius),
                 _colour(rng))]


def _disc(rng: np.random.Generator) -> list[Part]:
    radius, height = rng.uniform(0.008, 0.035), rng.uniform(0.005, 0.025)
    parts = [Part("disc", Cylinder(radius, height), _at(z=height / 2), _colour(rng))]
    if rng.uniform() < 0.3:
        knob_radius, knob_height = rng.uniform(0.3, 0.6) * radius, rng.uniform(0.004, 0.01)
        parts.append(Part("knob", Cylinder(knob_radius, knob_height), _at(z=height + knob_height / 2), _colour(rng)))
    return parts


def _capsule(rng: np.random.Generator) -> list[Part]:
    radius, length = rng.uniform(0.005, 0.018), rng.uniform(0.01, 0.08)
    return [Part("capsule", Capsule(radius, length), _along_x(0.0, radius), _colour(rng))]


def _ellipsoid(rng: np.random.Generator) -> list[Part]:
    a, b = rng.uniform(0.012, 0.045), rng.uniform(0.007, 0.025)
    c = rng.uniform(0.005, min(b, 0.018))
    return [Part("ellipsoid", Ellipsoid((a, b, c)), _at(z=c), _colour(rng))]


def _screwdriver(rng: np.random.Generator) -> list[Part]:
    handle_radius, handle_length = rng.uniform(0.007, 0.015), rng.uniform(0.05, 0.10)
    shaft_radius, shaft_length = rng.uniform(0.0015, 0.004), rng.uniform(0.04, 0.12)
    ferrule = rng.uniform(0.004, 0.012) if rng.uniform() < 0.5 else 0.0
    x0 = -(handle_length + ferrule + shaft_length) / 2
    z = handle_radius
    parts = [Part("handle", Cylinder(handle_radius, handle_length), _along_x(x0 + handle_length / 2, z), _colour(rng))]
    x = x0 + handle_length
    if ferrule:
        parts.append(Part("ferrule", Cylinder(0.9 * handle_radius, ferrule), _along_x(x + ferrule / 2, z),
                          (0.08, 0.08, 0.08, 1.0)))
        x += ferrule
    parts.append(Part("shaft", Cylinder(shaft_radius, shaft_length), _along_x(x + shaft_length / 2, z), STEEL))
    return parts


def _two_bars(rng: np.random.Generator, tee: bool) -> list[Part]:
    """A T (the second bar across the first's end, centred) or an L (across its end, flush with a side)."""
    la, wa = rng.uniform(0.04, 0.10), rng.uniform(0.008, 0.03)
    lb, wb = rng.uniform(0.03, 0.08), rng.uniform(0.008, 0.03)
    t = rng.uniform(0.006, 0.025)
    colour = _colour(rng)
    colours = (colour, colour if rng.uniform() < 0.7 else _colour(rng))
    yb = 0.0 if tee else lb / 2 - wa / 2
    # Bar a along x from -la/2 to la/2; bar b along y across its +x end.
    parts = [(la, wa, 0.0, 0.0), (wb, lb, la / 2 - wb / 2, yb)]
    xs = [x for sx, _, cx, _ in parts for x in (cx - sx / 2, cx + sx / 2)]
    ys = [y for _, sy, _, cy in parts for y in (cy - sy / 2, cy + sy / 2)]
    mx, my = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
    return [Part(name, Box((sx, sy, t)), _at(cx - mx, cy - my, t / 2), rgba)
            for name, (sx, sy, cx, cy), rgba in zip(("stem", "bar"), parts, colours)]


def _ring(rng: np.random.Generator) -> list[Part]:
    n = int(rng.integers(8, 15))
    outer, wall, height = rng.uniform(0.016, 0.04), rng.uniform(0.003, 0.01), rng.uniform(0.008, 0.025)
    middle = outer - wall / 2
    segment = 2 * outer * math.tan(math.pi / n)  # outer corners meet: a regular polygon outside, overlaps inside
    colour = _colour(rng)
    return [Part(f"segment{k}", Box((wall, segment, height)),
                 _at(middle * math.cos(2 * math.pi * k / n), middle * math.sin(2 * math.pi * k / n), height / 2,
                     2 * math.pi * k / n), colour) for k in range(n)]


def _dumbbell(rng: np.random.Generator) -> list[Part]:
    rod_radius, rod_length = rng.uniform(0.003, 0.008), rng.uniform(0.04, 0.10)
    ball_radius = rng.uniform(max(rod_radius + 0.002, 0.008), 0.016)
    colour = _colour(rng)
    return [Part("rod", Cylinder(rod_radius, rod_length), _along_x(0.0, ball_radius), STEEL if rng.uniform() < 0.5
                 else colour),
            *(Part(f"ball{i}", Sphere(ball_radius), _at(side * rod_length / 2, 0.0, ball_radius), colour)
              for i, side in enumerate((-1, 1)))]


_BUILDERS = {"box": _box, "cylinder": _cylinder, "disc": _disc, "capsule": _capsule, "ellipsoid": _ellipsoid,
             "screwdriver": _screwdriver, "tee": lambda rng: _two_bars(rng, True),
             "ell": lambda rng: _two_bars(rng, False), "ring": _ring, "dumbbell": _dumbbell}


@cache
def generate(seed: int, index: int) -> ShapeSpec:
    """Shape ``index`` of ``seed``: family ``FAMILIES[index % 10]``, sizes, colours and density drawn from
    ``default_rng([seed, index])``; the mass (density times the parts' volume) within 3 g-0.1 kg."""
    family = FAMILIES[index % len(FAMILIES)]
    rng = np.random.default_rng([seed, index, _SALT])
    parts = tuple(_BUILDERS[family](rng))
    volume = sum(p.geometry.volume() for p in parts)
    mass = float(np.clip(rng.uniform(*DENSITY) * volume, MIN_MASS, MAX_MASS))
    return ShapeSpec(f"shape{index:03d}_{family}", family, parts, round(mass, 5))
