"""The three robots, authored from primitives with the published kinematics of ``shared/ROBOTS.md``.

Every gripper follows one convention so planning code serves all three robots:

* the tool frame ``G`` has +x along the approach (palm towards finger tips) and +y along the closing
  direction, z = x cross y; its origin sits between the finger pads;
* two prismatic finger joints, the "l" finger declared first, both with axis -y_G, so that (as with
  Drake's Schunk WSG) q0 = q1 = 0 is closed, opening means q0 < 0 < q1 and the opening is q1 - q0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from drake_grasp.assets.sdf import (
    Box,
    CollisionFilter,
    Cylinder,
    Frame,
    Hydroelastic,
    Joint,
    Link,
    Model,
    Pose,
    Shape,
    Sphere,
)

PI = math.pi
ALONG_X = (0.0, PI / 2, 0.0)  # rpy turning a z-axis cylinder onto x
ALONG_Y = (PI / 2, 0.0, 0.0)  # rpy turning a z-axis cylinder onto y
DARK = (0.15, 0.15, 0.17, 1.0)
LIGHT = (0.82, 0.82, 0.85, 1.0)
ORANGE = (0.95, 0.45, 0.1, 1.0)
PAD_FRICTION = 1.2
# Compliant finger pads (rubber-like), so that a grasp is a contact patch, not one point it can pivot about.
PAD_CONTACT = Hydroelastic(modulus=2e6, dissipation=5.0)


def _along_x(name: str, radius: float, x0: float, x1: float, rgba=LIGHT) -> Shape:
    return Shape(name, Cylinder(radius, x1 - x0), ((x0 + x1) / 2, 0, 0, *ALONG_X), rgba)


def _along_z(name: str, radius: float, z0: float, z1: float, rgba=LIGHT) -> Shape:
    return Shape(name, Cylinder(radius, z1 - z0), (0, 0, (z0 + z1) / 2, 0, 0, 0), rgba)


@dataclass(frozen=True)
class GripperSpec:
    """A parallel gripper laid out along the +x axis of its palm frame (palm frame = tool axes)."""

    prefix: str
    palm_mass: float
    palm_size: tuple[float, float, float]  # x (depth), y, z; starts at palm-frame x = palm_x0
    palm_x0: float
    finger_x0: float  # finger root along x
    finger_x1: float  # finger tip along x
    finger_thickness: float  # along y
    finger_height: float  # along z
    finger_mass: float
    max_half_opening: float
    min_half_opening: float
    tool_x: float  # tool frame along x
    velocity: float
    effort: float


def add_gripper(model: Model, parent: str, palm_pose: Pose, spec: GripperSpec) -> None:
    """Palm welded to ``parent`` at ``palm_pose`` (palm frame axes = tool axes), two fingers, tool frame."""
    p = spec.prefix
    palm = f"{p}_gripper_palm_link"
    sx, sy, sz = spec.palm_size
    model.links.append(
        Link(palm, spec.palm_mass, [Shape("palm", Box(spec.palm_size), (spec.palm_x0 + sx / 2, 0, 0, 0, 0, 0), DARK)],
             pose=palm_pose, relative_to=parent)
    )
    model.joints.append(Joint(f"{p}_gripper_palm_joint", "fixed", parent, palm))
    length = spec.finger_x1 - spec.finger_x0
    fingers = []
    for side, sign, lower, upper in (
        ("l", 1.0, -spec.max_half_opening, -spec.min_half_opening),
        ("r", -1.0, spec.min_half_opening, spec.max_half_opening),
    ):
        name = f"{p}_gripper_{side}_finger_link"
        centre = (spec.finger_x0 + length / 2, sign * spec.finger_thickness / 2, 0, 0, 0, 0)
        pad = Shape("pad", Box((length, spec.finger_thickness, spec.finger_height)), centre, ORANGE,
                    friction=PAD_FRICTION, hydroelastic=PAD_CONTACT)
        model.links.append(Link(name, spec.finger_mass, [pad], relative_to=palm))
        model.joints.append(
            Joint(f"{p}_gripper_{side}_finger_joint", "prismatic", palm, name, axis=(0, -1, 0),
                  lower=lower, upper=upper, velocity=spec.velocity, effort=spec.effort, damping=0.5)
        )
        fingers.append(name)
    model.frames.append(Frame(f"{p}_gripper_tool_frame", palm, (spec.tool_x, 0, 0, 0, 0, 0)))
    model.filters.append(CollisionFilter(f"{p}_gripper", [palm, *fingers]))


@dataclass(frozen=True)
class ChainLink:
    """One revolute joint of a serial arm and the link it moves (at ``pose`` from the parent link)."""

    joint: str
    link: str
    pose: Pose
    axis: tuple[float, float, float]
    limits: tuple[float, float] | None  # None: continuous
    velocity: float
    effort: float
    mass: float
    shapes: list[Shape]


def add_chain(model: Model, parent: str, chain: list[ChainLink], damping: float) -> list[str]:
    """Append a serial chain of revolute joints below ``parent``; returns the link names in order."""
    links = []
    for c in chain:
        lower, upper = c.limits or (None, None)
        model.links.append(Link(c.link, c.mass, c.shapes, pose=c.pose, relative_to=parent))
        model.joints.append(Joint(c.joint, "revolute", parent, c.link, c.axis, lower, upper, c.velocity, c.effort,
                                  damping=damping))
        links.append(c.link)
        parent = c.link
    return links


# ----------------------------------------------------------------------------------------------
# PR2
# ----------------------------------------------------------------------------------------------
PR2_GRIPPER = dict(
    palm_mass=0.58, palm_size=(0.10, 0.075, 0.05), palm_x0=0.02, finger_x0=0.12, finger_x1=0.198,
    finger_thickness=0.0085, finger_height=0.022, finger_mass=0.08, max_half_opening=0.045,
    min_half_opening=0.0, tool_x=0.18, velocity=0.2, effort=80.0,
)

# joint, parent offset (None: the shoulder), axis, (lower, upper) or None, velocity, effort, link mass
_PR2_ARM = (
    ("shoulder_pan", None, (0, 0, 1), None, 2.088, 60.0, 25.80),
    ("shoulder_lift", (0.1, 0, 0), (0, 1, 0), (-0.5236, 1.3963), 2.082, 60.0, 2.75),
    ("upper_arm_roll", (0, 0, 0), (1, 0, 0), None, 3.27, 40.0, 6.12),
    ("elbow_flex", (0.4, 0, 0), (0, 1, 0), (-2.3213, 0.0), 3.3, 40.0, 1.90),
    ("forearm_roll", (0, 0, 0), (1, 0, 0), None, 3.6, 30.0, 2.68),
    ("wrist_flex", (0.321, 0, 0), (0, 1, 0), (-2.094, 0.0), 3.078, 20.0, 0.614),
    ("wrist_roll", (0, 0, 0), (1, 0, 0), None, 3.6, 20.0, 0.10),
)
_PR2_ARM_LIMITS = {
    "r": {"shoulder_pan": (-2.2854, 0.7146), "upper_arm_roll": (-3.9, 0.8)},
    "l": {"shoulder_pan": (-0.7146, 2.2854), "upper_arm_roll": (-0.8, 3.9)},
}


def _pr2_arm_shapes(joint: str) -> list[Shape]:
    return {
        "shoulder_pan": [_along_z("housing", 0.085, -0.22, 0.10, LIGHT)],
        "shoulder_lift": [Shape("hub", Cylinder(0.065, 0.13), (0, 0, 0, *ALONG_Y), DARK)],
        "upper_arm_roll": [_along_x("upper_arm", 0.055, 0.09, 0.34, LIGHT)],
        "elbow_flex": [Shape("hub", Cylinder(0.05, 0.10), (0, 0, 0, *ALONG_Y), DARK)],
        "forearm_roll": [_along_x("forearm", 0.045, 0.07, 0.27, LIGHT)],
        "wrist_flex": [Shape("hub", Cylinder(0.032, 0.065), (0, 0, 0, *ALONG_Y), DARK)],
        "wrist_roll": [_along_x("flange", 0.03, 0.0, 0.02, DARK)],
    }[joint]


def pr2() -> Model:
    m = Model("pr2", comment="PR2-like dual-arm humanoid (pr2_description kinematics), base welded by the scenario.")
    m.links.append(
        Link("base_link", 116.0, [Shape("base", Box((0.66, 0.66, 0.28)), (0, 0, 0.089, 0, 0, 0), DARK)])
    )
    m.frames.append(Frame("base_footprint", "base_link", (0, 0, -0.051, 0, 0, 0)))
    m.links.append(
        Link("torso_lift_link", 36.25,
             [Shape("torso", Box((0.30, 0.20, 0.92)), (-0.10, 0, -0.16, 0, 0, 0), LIGHT)],
             pose=(-0.05, 0, 0.739675, 0, 0, 0), relative_to="base_link")
    )
    m.joints.append(Joint("torso_lift_joint", "prismatic", "base_link", "torso_lift_link", (0, 0, 1),
                          0.0, 0.31, 0.013, 10000.0, damping=100.0))
    m.links.append(
        Link("head_pan_link", 6.3, [_along_z("neck", 0.04, -0.09, 0.0, DARK)],
             pose=(-0.01707, 0, 0.38145, 0, 0, 0), relative_to="torso_lift_link")
    )
    m.joints.append(Joint("head_pan_joint", "revolute", "torso_lift_link", "head_pan_link", (0, 0, 1),
                          -3.007, 3.007, 6.0, 10.0))
    m.links.append(
        Link("head_tilt_link", 4.5,
             [Shape("head", Box((0.16, 0.32, 0.09)), (0.01, 0, 0.03, 0, 0, 0), LIGHT),
              Shape("kinect", Box((0.06, 0.28, 0.04)), (0.04, 0, 0.10, 0, 0, 0), DARK)],
             pose=(0.068, 0, 0, 0, 0, 0), relative_to="head_pan_link")
    )
    m.joints.append(Joint("head_tilt_joint", "revolute", "head_pan_link", "head_tilt_link", (0, 1, 0),
                          -0.471, 1.396, 5.0, 10.0))
    m.frames.append(Frame("head_camera_link", "head_tilt_link", (0.075, 0, 0.10, 0, 0, 0)))
    m.frames.append(Frame("head_camera_optical_frame", "head_camera_link", (0, 0, 0, -PI / 2, 0, -PI / 2)))
    m.filters.append(CollisionFilter("torso_head", ["torso_lift_link", "head_pan_link", "head_tilt_link"]))
    for side, y in (("r", -0.188), ("l", 0.188)):
        chain = [
            ChainLink(f"{side}_{joint}_joint", f"{side}_{joint}_link",
                      (0, y, 0, 0, 0, 0) if offset is None else (*offset, 0, 0, 0), axis,
                      _PR2_ARM_LIMITS[side].get(joint, limits), velocity, effort, mass, _pr2_arm_shapes(joint))
            for joint, offset, axis, limits, velocity, effort, mass in _PR2_ARM
        ]
        links = add_chain(m, "torso_lift_link", chain, damping=0.1)
        add_gripper(m, links[-1], (0, 0, 0, 0, 0, 0), GripperSpec(prefix=side, **PR2_GRIPPER))
        m.filters.append(CollisionFilter(f"{side}_arm", [*links, f"{side}_gripper_palm_link"]))
        m.filters.append(CollisionFilter(f"{side}_shoulder", ["torso_lift_link", *links[:3]]))
    return m


# ----------------------------------------------------------------------------------------------
# Schunk LWA 4D
# ----------------------------------------------------------------------------------------------
_DOWN = (-PI / 2, -PI / 2, 0.0)
_UP = (PI / 2, 0.0, PI / 2)
# (origin xyz, origin rpy, limit, velocity, effort, mass, shapes in the link frame)
_LWA4D = (
    ((0, 0, 0), (0, 0, 0), PI - 0.02, 0.436, 176.0, 3.6, [_along_z("link", 0.055, 0.012, 0.185)]),
    ((0, 0, 0.240), _DOWN, 2.12, 0.436, 176.0, 2.0, [Shape("hub", Sphere(0.062), rgba=DARK)]),
    ((0, 0, 0), _UP, PI - 0.02, 0.419, 100.0, 2.0, [_along_z("link", 0.05, 0.07, 0.26)]),
    ((0, 0, 0.328), _DOWN, 2.16, 0.419, 100.0, 1.2, [Shape("hub", Sphere(0.056), rgba=DARK)]),
    ((0, 0, 0), _UP, PI - 0.02, 0.436, 40.0, 1.2, [_along_z("link", 0.045, 0.065, 0.265)]),
    ((0, 0, 0.323), _DOWN, 2.07, 1.257, 40.0, 1.9, [Shape("hub", Sphere(0.05), rgba=DARK)]),
    ((0, 0, 0), _UP, 2.94, 1.257, 20.0, 0.05, [_along_z("flange", 0.04, 0.045, 0.0824, DARK)]),
)
LWA4D_GRIPPER = dict(
    palm_mass=0.8, palm_size=(0.07, 0.10, 0.07), palm_x0=0.0, finger_x0=0.07, finger_x1=0.13,
    finger_thickness=0.012, finger_height=0.025, finger_mass=0.06, max_half_opening=0.038,
    min_half_opening=0.0, tool_x=0.10, velocity=0.1, effort=80.0,
)


def lwa4d() -> Model:
    m = Model("lwa4d", comment="Schunk LWA 4D-like 7-DOF arm (schunk_description lwa4d kinematics) with a parallel gripper.")
    m.links.append(Link("arm_base_link", 2.0, [_along_z("plate", 0.075, 0.0, 0.012, DARK)]))
    chain = [ChainLink(f"arm_{i}_joint", f"arm_{i}_link", (*xyz, *rpy), (0, 0, 1), (-limit, limit), velocity, effort,
                       mass, shapes)
             for i, (xyz, rpy, limit, velocity, effort, mass, shapes) in enumerate(_LWA4D, start=1)]
    links = ["arm_base_link", *add_chain(m, "arm_base_link", chain, damping=0.1)]
    m.frames.append(Frame("arm_ee_link", "arm_7_link", (0, 0, 0.0824, 0, 0, 0)))
    # The gripper's palm frame carries the tool axes: x_G = z_ee (approach), y_G = y_ee.
    add_gripper(m, "arm_7_link", (0, 0, 0.0824, 0, -PI / 2, 0), GripperSpec(prefix="arm", **LWA4D_GRIPPER))
    m.filters.append(CollisionFilter("arm_chain", [*links, "arm_gripper_palm_link"]))
    return m


# ----------------------------------------------------------------------------------------------
# Low-cost 5-DOF arm (AL5D-like)
# ----------------------------------------------------------------------------------------------
_ARM5 = (
    # joint, link, origin z in parent, axis, velocity, effort, mass, shapes
    ("base_yaw", "base_yaw_link", 0.049, (0, 0, 1), 3.3, 2.0, 0.10, [_along_z("turntable", 0.04, 0.0, 0.02, DARK)]),
    ("shoulder", "upper_arm_link", 0.022, (0, 1, 0), 3.3, 2.0, 0.12,
     [Shape("upper_arm", Box((0.02, 0.036, 0.126)), (0, 0, 0.073, 0, 0, 0), LIGHT)]),
    ("elbow", "forearm_link", 0.146, (0, 1, 0), 4.5, 1.5, 0.10,
     [Shape("forearm", Box((0.018, 0.03, 0.167)), (0, 0, 0.0935, 0, 0, 0), LIGHT)]),
    ("wrist_pitch", "wrist_link", 0.187, (0, 1, 0), 5.0, 1.0, 0.05,
     [Shape("wrist", Box((0.02, 0.03, 0.012)), (0, 0, 0.01, 0, 0, 0), DARK)]),
    ("wrist_roll", "wrist_roll_link", 0.016, (0, 0, 1), 7.0, 0.5, 0.03, []),
)
ARM5_GRIPPER = dict(
    palm_mass=0.06, palm_size=(0.02, 0.06, 0.02), palm_x0=0.0, finger_x0=0.02, finger_x1=0.06,
    finger_thickness=0.006, finger_height=0.016, finger_mass=0.01, max_half_opening=0.021,
    min_half_opening=0.005, tool_x=0.039, velocity=0.1, effort=10.0,
)


def arm5() -> Model:
    m = Model("arm5", comment="Low-cost 5-DOF arm (AL5D-like: base yaw, shoulder, elbow, wrist pitch, wrist roll); straight up at zero.")
    m.links.append(Link("base_link", 0.4, [_along_z("base", 0.05, 0.0, 0.045, DARK)]))
    chain = [ChainLink(f"{joint}_joint", link, (0, 0, z, 0, 0, 0), axis, (-PI / 2, PI / 2), velocity, effort, mass,
                       shapes)
             for joint, link, z, axis, velocity, effort, mass, shapes in _ARM5]
    links = ["base_link", *add_chain(m, "base_link", chain, damping=0.01)]
    # Palm axes: x_G along the wrist axis (link z), y_G along link y; tool 0.055 past the wrist pitch axis.
    add_gripper(m, "wrist_roll_link", (0, 0, 0, 0, -PI / 2, 0), GripperSpec(prefix="arm", **ARM5_GRIPPER))
    m.filters.append(CollisionFilter("arm_chain", [*links, "arm_gripper_palm_link"]))
    return m


ROBOT_MODELS = {"pr2": pr2, "lwa4d": lwa4d, "arm5": arm5}


def write_robots(sdf_root: Path) -> list[Path]:
    """Write ``sdf/robots/<name>.sdf`` for each robot; returns the paths written."""
    out = []
    for name, build in ROBOT_MODELS.items():
        path = sdf_root / "robots" / f"{name}.sdf"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(build().xml())
        out.append(path)
    return out
