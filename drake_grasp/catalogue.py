"""The object catalogue: what every layer knows of the shipped objects, in one place.

Assets build the models from these sizes, perception reads the markers, covers and symmetries, grasping reads
the perception method and symmetry, the pipelines read how each object rests on a surface and the sizes they
grasp it by, and the experiments read the arm names. Nothing here imports the rest of the package.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

Symmetry = Literal["none", "x_half_turn", "x_axis"]
PerceptionMethod = Literal["color-markers", "homography"]
Turn = tuple[Literal["x", "y", "z"], float]  # a rotation about one of O's axes, in degrees

#: The PR2-like humanoid's arms, in the order every pipeline lists them.
ARMS: tuple[str, ...] = ("right", "left")

MARKER_RADIUS = 0.014  # m: larger than the screwdriver handle's radius, so a marker shows past it
COVER_LIFT = 0.0005  # m: a book cover's decal above the book's top face (the object frame's plane)

# m: sizes the model generator (assets/objects.py) builds and the pipelines read, in each object's frame O.
SCREWDRIVER_HANDLE = (-0.10, -0.008)  # the red handle's extent on O's x
# Its centre on O's x: the numbers' midpoint computes as -0.054000000000000006; this is the one the pipelines use.
SCREWDRIVER_HANDLE_X = -0.054
SCREWDRIVER_HANDLE_RADIUS = 0.012
BOX_SIZE = (0.11, 0.04, 0.04)  # along O's x, y and z
TABLE_TOP = (0.80, 1.20, 0.04)  # m: the table fixture's top, along its x, y and z (its surface 0.72 m up)
PEN_HALF_LENGTH = 0.07  # from O to the tip's end and to the cap's
PEN_BARREL_RADIUS = 0.005
PEN_CAP_RADIUS = 0.006
CUP_RADIUS = 0.04  # the wall's outside
CUP_HALF_HEIGHT = 0.05  # from O to the bottom and to the opening
COKE_BOTTLE_RADIUS = 0.033  # the body's
COKE_BOTTLE_HALF_HEIGHT = 0.105  # from O to the bottom and to the cap's top
MARKER_PEN_CAP_RADIUS = 0.0095  # the object "marker" (a marker pen), not the tools' marker spheres
TAPE_RADII = (0.019, 0.03)  # the tape roll's core hole and its outside
TAPE_WIDTH = 0.02  # the tape roll's, along its axis
BOTTLE_CAP_HALF_HEIGHT = 0.006
GLUE_STICK_CAP_RADIUS = 0.0125  # its widest part


@dataclass(frozen=True)
class Markers:
    """Two marker spheres on the tool's x axis, yellow at -half_span and green at +half_span."""

    half_span: float  # m, from O to each marker centre
    roll: Literal["body_plane", "canonical"]  # how vision finds the roll about x
    radius: float = MARKER_RADIUS


@dataclass(frozen=True)
class Cover:
    """A planar textured cover on the object's +z face, its image's top-left corner at (-w/2, h/2)."""

    size: tuple[float, float]  # m, width along x and height along y
    lift: float = COVER_LIFT


@dataclass(frozen=True)
class PoseClasses:
    """An object's pose classes for pose-class (shared/DATA.md): lying on the table, ``lying`` classes of 30 deg of
    yaw each, over a yaw period of ``lying`` x 30 deg (the rest folds by the object's symmetry); ``upright``: one
    more class standing up (yaw free)."""

    lying: int
    upright: bool = False

    @property
    def period_deg(self) -> float:
        return 30.0 * self.lying


@dataclass(frozen=True)
class Rest:
    """How an object lies on a horizontal surface S, at yaw 0: R_SO is the product of ``turns`` in their order
    (R_SO = I without any) and O is ``height`` above S."""

    height: float  # m
    turns: tuple[Turn, ...] = ()


@dataclass(frozen=True)
class ObjectSpec:
    """One catalogued object."""

    name: str
    symmetry: Symmetry = "none"
    method: PerceptionMethod | None = None  # the trained-grasp pose method that sees it
    markers: Markers | None = None
    cover: Cover | None = None
    thickness: float | None = None  # m: books
    mass: float | None = None  # kg: books
    pose_classes: PoseClasses | None = None  # pose-class's object-pose classes
    rest: Rest | None = None  # how it lies on a table or bench
    standing_height: float | None = None  # m: O's height above a surface it stands upright on (R_SO = I)
    tags: tuple[str, ...] = field(default_factory=tuple)


OBJECTS: dict[str, ObjectSpec] = {spec.name: spec for spec in (
    ObjectSpec("wrench", "x_half_turn", "color-markers", Markers(0.076, "body_plane"), tags=("tool",)),
    ObjectSpec("screwdriver", "x_axis", "color-markers", Markers(0.116, "canonical"), pose_classes=PoseClasses(12),
               rest=Rest(MARKER_RADIUS), tags=("tool",)),  # on its two marker spheres
    ObjectSpec("sticker_book", "none", "homography", cover=Cover((0.20, 0.27)), thickness=0.012, mass=0.35,
               tags=("book",)),
    ObjectSpec("cartoon_book", "none", "homography", cover=Cover((0.19, 0.24)), thickness=0.02, mass=0.5,
               tags=("book",)),
    # Pose-class's objects (Yu et al.), in the order of their classes: box 6, screwdriver 12, pen 6, cup 12 lying
    # + upright, coke bottle 6 lying + upright = 44. Lying, their long axes along S's x.
    ObjectSpec("box", pose_classes=PoseClasses(6), rest=Rest(BOX_SIZE[2] / 2)),
    # Rolled 127 deg about its axis: the clip's edge and the cap on the table (with the clip on top a pen rolls).
    ObjectSpec("pen", pose_classes=PoseClasses(6), rest=Rest(PEN_CAP_RADIUS, (("x", 127.0),))),
    ObjectSpec("cup", pose_classes=PoseClasses(12, upright=True), rest=Rest(CUP_RADIUS, (("y", 90.0), ("z", 180.0))),
               standing_height=CUP_HALF_HEIGHT),  # lying: handle up
    ObjectSpec("coke_bottle", pose_classes=PoseClasses(6, upright=True), rest=Rest(COKE_BOTTLE_RADIUS, (("y", 90.0),)),
               standing_height=COKE_BOTTLE_HALF_HEIGHT),
    # Grasp-rectangle's (Table III) others: the marker on its cap, the glue stick on its side, the others flat.
    ObjectSpec("marker", rest=Rest(MARKER_PEN_CAP_RADIUS)),
    ObjectSpec("tape_roll", rest=Rest(TAPE_WIDTH / 2)),
    ObjectSpec("bottle_cap", rest=Rest(BOTTLE_CAP_HALF_HEIGHT)),
    ObjectSpec("glue_stick", rest=Rest(GLUE_STICK_CAP_RADIUS, (("y", 90.0),))),
)}
POSE_CLASS_OBJECTS = ("box", "screwdriver", "pen", "cup", "coke_bottle")  # the order of the 44 classes


def cover_texture(name: str) -> str:
    """The file name of book ``name``'s cover texture under ``sdf/textures/``."""
    return f"{name}_cover.png"


def objects_seen_by(method: str) -> list[str]:
    """The catalogued objects a pose method is made for."""
    return [o.name for o in OBJECTS.values() if o.method == method]


def perception_methods() -> list[str]:
    """The pose-estimation methods (each estimates a catalogue object's pose)."""
    return sorted({o.method for o in OBJECTS.values() if o.method is not None})


RECTANGLE_METHOD = "grasp-rectangle"  # perceive's other kind of method: grasp rectangles, no object's pose


def object_spec(name: str) -> ObjectSpec:
    """The catalogue entry of ``name``; KeyError names the known ones."""
    try:
        return OBJECTS[name]
    except KeyError:
        raise KeyError(f"unknown object '{name}' (known: {', '.join(OBJECTS)})") from None


# Views of the catalogue by size, for the model generators and the estimators.
MARKER_HALF_SPAN: dict[str, float] = {o.name: o.markers.half_span for o in OBJECTS.values() if o.markers}
COVER_SIZES: dict[str, tuple[float, float]] = {o.name: o.cover.size for o in OBJECTS.values() if o.cover}
BOOK_THICKNESS: dict[str, float] = {o.name: o.thickness for o in OBJECTS.values() if o.thickness is not None}
BOOK_MASS: dict[str, float] = {o.name: o.mass for o in OBJECTS.values() if o.mass is not None}
# Views of how the objects rest, for the pipelines (``poses.rest_rotation`` makes a rest's R_SO).
RESTS: dict[str, Rest] = {o.name: o.rest for o in OBJECTS.values() if o.rest is not None}
REST_HEIGHT: dict[str, float] = {name: rest.height for name, rest in RESTS.items()}
STANDING_HEIGHT: dict[str, float] = {o.name: o.standing_height for o in OBJECTS.values()
                                     if o.standing_height is not None}
