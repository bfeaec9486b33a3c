"""A small SDFormat 1.9 writer: links with primitive geometry and consistent inertia, joints, frames.

Poses are ``(x, y, z, roll, pitch, yaw)`` tuples (metres, radians), written ``relative_to`` a named frame,
so a child link sits at its URDF joint origin and the joint (at the child origin) takes the URDF axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

Pose = tuple[float, float, float, float, float, float]
Rgba = tuple[float, float, float, float]
IDENTITY: Pose = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def _fmt(values: Sequence[float]) -> str:
    return " ".join(f"{v:.15g}" if abs(v) > 1e-15 else "0" for v in values)


def pose_xml(pose: Pose, relative_to: str | None = None) -> str:
    attr = f' relative_to="{relative_to}"' if relative_to else ""
    return f"<pose{attr}>{_fmt(pose)}</pose>"


@dataclass(frozen=True)
class Box:
    size: tuple[float, float, float]

    def xml(self) -> str:
        return f"<box><size>{_fmt(self.size)}</size></box>"

    def volume(self) -> float:
        x, y, z = self.size
        return x * y * z

    def unit_inertia(self) -> tuple[float, float, float]:
        x, y, z = self.size
        return ((y * y + z * z) / 12, (x * x + z * z) / 12, (x * x + y * y) / 12)


@dataclass(frozen=True)
class Cylinder:
    """A cylinder along the geometry frame's z axis."""

    radius: float
    length: float

    def xml(self) -> str:
        return f"<cylinder><radius>{self.radius:.15g}</radius><length>{self.length:.15g}</length></cylinder>"

    def volume(self) -> float:
        return math.pi * self.radius**2 * self.length

    def unit_inertia(self) -> tuple[float, float, float]:
        r, h = self.radius, self.length
        ixx = (3 * r * r + h * h) / 12
        return (ixx, ixx, r * r / 2)


@dataclass(frozen=True)
class Sphere:
    radius: float

    def xml(self) -> str:
        return f"<sphere><radius>{self.radius:.15g}</radius></sphere>"

    def volume(self) -> float:
        return 4 / 3 * math.pi * self.radius**3

    def unit_inertia(self) -> tuple[float, float, float]:
        i = 2 / 5 * self.radius**2
        return (i, i, i)


@dataclass(frozen=True)
class Mesh:
    """A visual mesh (OBJ with its material), referenced relative to the SDF file."""

    uri: str
    scale: float = 1.0

    def xml(self) -> str:
        return f"<mesh><uri>{self.uri}</uri><scale>{_fmt((self.scale,) * 3)}</scale></mesh>"


@dataclass(frozen=True)
class Capsule:
    """A capsule along the geometry frame's z axis: a cylinder of ``length`` capped by two half balls."""

    radius: float
    length: float

    def xml(self) -> str:
        return f"<capsule><radius>{self.radius:.15g}</radius><length>{self.length:.15g}</length></capsule>"

    def volume(self) -> float:
        return math.pi * self.radius ** 2 * (self.length + 4 / 3 * self.radius)

    def unit_inertia(self) -> tuple[float, float, float]:
        r, h = self.radius, self.length
        cylinder, balls = math.pi * r * r * h, 4 / 3 * math.pi * r ** 3
        total = cylinder + balls
        izz = (cylinder * r * r / 2 + balls * 2 * r * r / 5) / total
        ixx = (cylinder * (h * h / 12 + r * r / 4) + balls * (2 * r * r / 5 + h * h / 4 + 3 * h * r / 8)) / total
        return (ixx, ixx, izz)


@dataclass(frozen=True)
class Ellipsoid:
    """An ellipsoid with semi-axes ``radii`` along the geometry frame's x, y and z."""

    radii: tuple[float, float, float]

    def xml(self) -> str:
        return "<ellipsoid><radii>" + " ".join(f"{r:.15g}" for r in self.radii) + "</radii></ellipsoid>"

    def volume(self) -> float:
        a, b, c = self.radii
        return 4 / 3 * math.pi * a * b * c

    def unit_inertia(self) -> tuple[float, float, float]:
        a, b, c = self.radii
        return ((b * b + c * c) / 5, (a * a + c * c) / 5, (a * a + b * b) / 5)


Geometry = Box | Cylinder | Sphere | Capsule | Ellipsoid | Mesh


@dataclass(frozen=True)
class Hydroelastic:
    """Drake hydroelastic contact for a collision shape: compliant with ``modulus`` (Pa), or rigid when
    ``modulus`` is None. A contact patch between a compliant pad and a rigid object resists twisting,
    which point contact (one point per pair) cannot."""

    modulus: float | None = None
    resolution_hint: float | None = None  # m; needed for curved shapes
    dissipation: float | None = None  # Hunt-Crossley, s/m

    def xml(self) -> str:
        out = "<drake:rigid_hydroelastic/>" if self.modulus is None else (
            f"<drake:compliant_hydroelastic/><drake:hydroelastic_modulus>{self.modulus:.6g}</drake:hydroelastic_modulus>")
        if self.resolution_hint is not None:
            out += f"<drake:mesh_resolution_hint>{self.resolution_hint:.6g}</drake:mesh_resolution_hint>"
        if self.dissipation is not None:
            out += f"<drake:hunt_crossley_dissipation>{self.dissipation:.6g}</drake:hunt_crossley_dissipation>"
        return out


@dataclass(frozen=True)
class Shape:
    """One primitive of a link: a visual, a collision, or both, at ``pose`` in the link frame."""

    name: str
    geometry: Geometry
    pose: Pose = IDENTITY
    rgba: Rgba | None = (0.6, 0.6, 0.6, 1.0)
    diffuse_map: str | None = None
    visual: bool = True
    collision: bool = True
    friction: float | None = None
    hydroelastic: Hydroelastic | None = None

    def xml(self) -> str:
        out = []
        if self.visual:
            material = ""
            if self.rgba is not None or self.diffuse_map is not None:
                body = f"<diffuse>{_fmt(self.rgba)}</diffuse>" if self.rgba is not None else ""
                if self.diffuse_map is not None:
                    body += f"<drake:diffuse_map>{self.diffuse_map}</drake:diffuse_map>"
                material = f"<material>{body}</material>"
            out.append(
                f'<visual name="{self.name}_visual">{pose_xml(self.pose)}'
                f"<geometry>{self.geometry.xml()}</geometry>{material}</visual>"
            )
        if self.collision:
            props = self.hydroelastic.xml() if self.hydroelastic is not None else ""
            if self.friction is not None:
                props += (f"<drake:mu_dynamic>{self.friction:.6g}</drake:mu_dynamic>"
                          f"<drake:mu_static>{self.friction:.6g}</drake:mu_static>")
            if props:
                props = f"<drake:proximity_properties>{props}</drake:proximity_properties>"
            out.append(
                f'<collision name="{self.name}_collision">{pose_xml(self.pose)}'
                f"<geometry>{self.geometry.xml()}</geometry>{props}</collision>"
            )
        return "\n      ".join(out)


def inertia_of(shapes: Sequence[Shape], mass: float) -> tuple[tuple[float, float, float], tuple[float, ...]]:
    """Centre of mass and rotational inertia (about the COM, link axes) of ``mass`` spread over the
    solid primitives of ``shapes`` in proportion to their volume (rotations of the shapes about x/y/z
    by multiples of 90 deg are honoured; meshes and visual-only shapes carry no mass)."""
    solids = [s for s in shapes if s.collision and not isinstance(s.geometry, Mesh)]
    if not solids:
        solids = [s for s in shapes if not isinstance(s.geometry, Mesh)]
    if not solids:
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    volumes = [s.geometry.volume() for s in solids]
    total = sum(volumes)
    masses = [mass * v / total for v in volumes]
    com = tuple(sum(m * s.pose[i] for m, s in zip(masses, solids)) / mass for i in range(3))
    ixx = iyy = izz = 0.0
    for m, s in zip(masses, solids):
        unit = _rotate_diagonal(s.geometry.unit_inertia(), s.pose[3:])
        dx, dy, dz = (s.pose[i] - com[i] for i in range(3))
        ixx += m * (unit[0] + dy * dy + dz * dz)
        iyy += m * (unit[1] + dx * dx + dz * dz)
        izz += m * (unit[2] + dx * dx + dy * dy)
    return com, (ixx, iyy, izz)


def _rotate_diagonal(diag: tuple[float, float, float], rpy: Sequence[float]) -> tuple[float, float, float]:
    """Diagonal inertia after a rotation that maps axes onto axes (quarter turns)."""
    import numpy as np
    from pydrake.math import RollPitchYaw

    R = np.abs(np.round(RollPitchYaw(*rpy).ToRotationMatrix().matrix(), 6))
    rotated = R @ np.diag(diag) @ R.T
    return (float(rotated[0, 0]), float(rotated[1, 1]), float(rotated[2, 2]))


@dataclass
class Link:
    name: str
    mass: float
    shapes: list[Shape] = field(default_factory=list)
    pose: Pose = IDENTITY
    relative_to: str | None = None
    gravity: bool = True

    def xml(self) -> str:
        com, (ixx, iyy, izz) = inertia_of(self.shapes, self.mass)
        floor = 1e-6 * max(self.mass, 1e-3)
        ixx, iyy, izz = (max(i, floor) for i in (ixx, iyy, izz))
        shapes = "\n      ".join(s.xml() for s in self.shapes)
        return (
            f'  <link name="{self.name}">\n'
            f"    {pose_xml(self.pose, self.relative_to)}\n"
            f"    <inertial>{pose_xml((*com, 0, 0, 0))}<mass>{self.mass:.15g}</mass>"
            f"<inertia><ixx>{ixx:.15g}</ixx><iyy>{iyy:.15g}</iyy><izz>{izz:.15g}</izz>"
            f"<ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>\n"
            f"      {shapes}\n"
            f"  </link>"
        )


@dataclass
class Joint:
    """A joint at the child link's origin; ``axis`` in the child frame."""

    name: str
    type: str  # revolute | prismatic | fixed | ball (fixed and ball joints take no axis)
    parent: str
    child: str
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float | None = None
    upper: float | None = None
    velocity: float | None = None
    effort: float | None = None
    damping: float = 0.0

    def xml(self) -> str:
        head = f'  <joint name="{self.name}" type="{self.type}">\n    <parent>{self.parent}</parent><child>{self.child}</child>\n'
        if self.type in ("fixed", "ball"):
            return head + "  </joint>"
        limit = ""
        if self.lower is not None:
            limit += f"<lower>{self.lower:.15g}</lower><upper>{self.upper:.15g}</upper>"
        if self.velocity is not None:
            limit += f"<velocity>{self.velocity:.15g}</velocity>"
        if self.effort is not None:
            limit += f"<effort>{self.effort:.15g}</effort>"
        return (
            head
            + f"    <axis><xyz>{_fmt(self.axis)}</xyz><limit>{limit}</limit>"
            f"<dynamics><damping>{self.damping:.15g}</damping></dynamics></axis>\n  </joint>"
        )


@dataclass
class Frame:
    name: str
    attached_to: str
    pose: Pose = IDENTITY

    def xml(self) -> str:
        return f'  <frame name="{self.name}" attached_to="{self.attached_to}">{pose_xml(self.pose)}</frame>'


@dataclass
class CollisionFilter:
    """Bodies whose geometries never collide with one another."""

    name: str
    members: list[str]

    def xml(self) -> str:
        members = "".join(f"<drake:member>{m}</drake:member>" for m in self.members)
        return (
            f'  <drake:collision_filter_group name="{self.name}">{members}'
            f"<drake:ignored_collision_filter_group>{self.name}</drake:ignored_collision_filter_group>"
            f"</drake:collision_filter_group>"
        )


@dataclass
class Model:
    name: str
    links: list[Link] = field(default_factory=list)
    joints: list[Joint] = field(default_factory=list)
    frames: list[Frame] = field(default_factory=list)
    filters: list[CollisionFilter] = field(default_factory=list)
    static: bool = False
    comment: str = ""

    def xml(self) -> str:
        parts = [link.xml() for link in self.links] + [j.xml() for j in self.joints]
        parts += [f.xml() for f in self.frames] + [c.xml() for c in self.filters]
        static = "  <static>true</static>\n" if self.static else ""
        comment = f"<!-- {self.comment} -->\n" if self.comment else ""
        return (
            '<?xml version="1.0"?>\n'
            "<!-- Generated by drake_grasp.assets; edit the generator, not this file. -->\n"
            f"{comment}"
            '<sdf version="1.9" xmlns:drake="http://drake.mit.edu">\n'
            f'<model name="{self.name}">\n{static}'
            + "\n".join(parts)
            + "\n</model>\n</sdf>\n"
        )
