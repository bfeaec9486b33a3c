"""The object catalogue: what every layer knows of the shipped objects, in one place.

Assets build the models from these sizes, perception reads the markers, covers and symmetries, grasping reads
the perception method and symmetry, and the experiments read the arm names. Nothing here imports the rest of
the package.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

Symmetry = Literal["none", "x_half_turn", "x_axis"]
PerceptionMethod = Literal["color-markers", "homography"]

#: The PR2-like humanoid's arms, in the order every pipeline lists them.
ARMS: tuple[str, ...] = ("right", "left")

MARKER_RADIUS = 0.014  # m: larger than the screwdriver handle's radius, so a marker shows past it
COVER_LIFT = 0.0005  # m: a book cover's decal above the book's top face (the object frame's plane)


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
    tags: tuple[str, ...] = field(default_factory=tuple)


OBJECTS: dict[str, ObjectSpec] = {spec.name: spec for spec in (
    ObjectSpec("wrench", "x_half_turn", "color-markers", Markers(0.076, "body_plane"), tags=("tool",)),
    ObjectSpec("screwdriver", "x_axis", "color-markers", Markers(0.116, "canonical"), pose_classes=PoseClasses(12),
               tags=("tool",)),
    ObjectSpec("sticker_book", "none", "homography", cover=Cover((0.20, 0.27)), thickness=0.012, mass=0.35,
               tags=("book",)),
    ObjectSpec("cartoon_book", "none", "homography", cover=Cover((0.19, 0.24)), thickness=0.02, mass=0.5,
               tags=("book",)),
    # Pose-class's objects (Yu et al.), in the order of their classes: box 6, screwdriver 12, pen 6, cup 12 lying
    # + upright, coke bottle 6 lying + upright = 44.
    ObjectSpec("box", pose_classes=PoseClasses(6)),
    ObjectSpec("pen", pose_classes=PoseClasses(6)),
    ObjectSpec("cup", pose_classes=PoseClasses(12, upright=True)),
    ObjectSpec("coke_bottle", pose_classes=PoseClasses(6, upright=True)),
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
