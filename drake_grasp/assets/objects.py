"""SDFormat models of the graspable objects and the fixtures, written to ``<sdf_root>/objects/``.

Graspable objects: model name = file stem, one link ``body`` whose frame is the object frame O.

* ``screwdriver``: O midway between the yellow (handle end) and green (tip end) marker centres, which sit at
  x = -/+ ``catalogue.MARKER_HALF_SPAN["screwdriver"]``; +x from yellow to green. The tool is symmetric about x,
  so y and z only complete a right-handed frame (lying on a table, z is taken as up).
* ``wrench``: O midway between the yellow and green marker centres (x = -0.076 and +0.076, in the two heads);
  +x from yellow to green, +y across the bar, +z normal to the flat face.
* ``sticker_book``, ``cartoon_book``: O at the centre of the top face, under the cover; +x along the cover
  width (image columns increasing), +y along the cover height from the image's bottom row to its top row
  (image rows increase along -y), +z out of the cover; the pages fill z in [-thickness, 0]. The cover is a
  textured quad 0.5 mm above the face. With cover size W x H (``catalogue.COVER_SIZES``) the image corners
  (pixel edges) lie at::

      top-left     (col 0, row 0)          -> (-W/2, +H/2, 0.0005)
      top-right    (col w, row 0)          -> (+W/2, +H/2, 0.0005)
      bottom-right (col w, row h)          -> (+W/2, -H/2, 0.0005)
      bottom-left  (col 0, row h)          -> (-W/2, -H/2, 0.0005)

  so the centre of pixel (c, r) of a w x h pixel image is at ((c + 0.5) W / w - W/2, H/2 - (r + 0.5) H / h).
* ``cup``: O on the cup axis at mid-height (the centre of the body without its handle), +z out of the
  opening, +x towards the handle.
* ``coke_bottle``, ``glue_stick``, ``bottle_cap``, ``tape_roll``: O at the bounding-box centre, +z along the
  axis (towards the cap, out of the cap's closed top, or either face of the roll), x and y arbitrary.
* ``pen``, ``marker``: O at the centre of the barrel's bounding box, +x along the axis from the writing end
  to the cap end; the pen's clip is on its +z side.
* ``box``: O at the centre, axes along its ``catalogue.BOX_SIZE`` edges; a green carton all round.

Apart from the tool markers, nothing here is yellow or green, so colour segmentation of the markers is safe.

Fixtures (root link ``base``, which a scenario welds to the world; a fixture's own links never collide):

* ``table`` (top 0.80 x 1.20, surface 0.72 up) and ``bench`` (top 0.60 x 0.90, surface 0.75 up): ``base``
  origin on the floor under the centre of the top; frame ``top`` at the centre of the top surface, z up.
* ``tripod``: ``base`` (three legs on the floor) -x-> ``slide_x`` -y-> ``slide_y`` -z-> ``column``
  -ball-> ``head``. Prismatic joints ``x``, ``y`` (+/-1 m) and ``z`` ([0.3, 1.6] m) put the column top,
  which is the ``column`` and ``head`` origin, at (x, y, z) in ``base``; the ball joint ``ball`` turns
  ``head``. Frame ``grip`` = ``head`` origin + (0, 0, 0.05), axes as ``head``: weld a held object's O there.
  The head's geometry (ball r = 0.02, clamp) stays below z = 0.034 in ``head``.
* ``hand``: the same chain, with ``lift`` (joint ``z``, [0.3, 1.8] m, no geometry) for ``column``, a bare
  ``base`` anchor, and ``palm`` (joint ``ball``) as the end link, carrying a right hand. ``palm`` frame:
  origin at the wrist, +x from the wrist towards the fingers, +y towards the thumb, +z out of the back of
  the hand (the palm faces -z); the forearm runs along -x. The thumb tip presses the index fingertip pad at
  the pinch point ``PINCH`` (about (0.158, 0.028, -0.034) in ``palm``); frame ``grip`` is 1.6 cm beyond it
  along +x, axes as ``palm``, so a 2.5 cm diameter object centred at ``grip`` clears the index tip and the
  thumb by about 2 mm. Larger objects held there overlap the fingers: filter their collisions with ``palm``.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np

from drake_grasp.catalogue import (
    BOOK_MASS,
    BOOK_THICKNESS,
    BOTTLE_CAP_HALF_HEIGHT,
    BOX_SIZE,
    COKE_BOTTLE_HALF_HEIGHT,
    COKE_BOTTLE_RADIUS,
    COVER_LIFT,
    COVER_SIZES,
    CUP_HALF_HEIGHT,
    CUP_RADIUS,
    GLUE_STICK_CAP_RADIUS,
    MARKER_HALF_SPAN,
    MARKER_PEN_CAP_RADIUS,
    MARKER_RADIUS,
    PEN_BARREL_RADIUS,
    PEN_CAP_RADIUS,
    PEN_HALF_LENGTH,
    SCREWDRIVER_HANDLE,
    SCREWDRIVER_HANDLE_RADIUS,
    TABLE_TOP,
    TAPE_RADII,
    TAPE_WIDTH,
    cover_texture,
)
from drake_grasp.errors import UserError

from .sdf import (
    IDENTITY,
    Box,
    CollisionFilter,
    Cylinder,
    Frame,
    Hydroelastic,
    Joint,
    Link,
    Mesh,
    Model,
    Pose,
    Rgba,
    Shape,
    Sphere,
)

Vec3 = tuple[float, float, float]

FRICTION = 1.0
# Graspable objects are rigid hydroelastic: against the grippers' compliant pads a grasp is a contact patch
# that resists the object twisting about the closing axis. Fixtures keep point contact.
OBJECT_CONTACT = Hydroelastic(resolution_hint=0.005)
YELLOW: Rgba = (1.0, 0.9, 0.0, 1.0)
GREEN: Rgba = (0.0, 0.8, 0.1, 1.0)
RED: Rgba = (0.8, 0.08, 0.08, 1.0)
BLUE: Rgba = (0.1, 0.25, 0.85, 1.0)
BLACK: Rgba = (0.08, 0.08, 0.08, 1.0)
WHITE: Rgba = (0.94, 0.94, 0.92, 1.0)
PURPLE: Rgba = (0.5, 0.2, 0.7, 1.0)
STEEL: Rgba = (0.72, 0.73, 0.76, 1.0)
DARK: Rgba = (0.22, 0.22, 0.24, 1.0)
SKIN: Rgba = (0.9, 0.72, 0.6, 1.0)
PAGES: Rgba = (0.95, 0.94, 0.89, 1.0)
SLIDE_RANGE = 1.0
FINGER = 0.017  # finger box width and thickness
KNUCKLE_X = 0.09
INDEX_Y, INDEX_LENGTH, INDEX_BEND = 0.028, 0.075, 0.35  # index and middle fingers pitch down by INDEX_BEND
#: The index fingertip's pad edge in ``palm``, where the thumb tip presses.
PINCH: Vec3 = (
    KNUCKLE_X + INDEX_LENGTH * math.cos(INDEX_BEND) - FINGER / 2 * math.sin(INDEX_BEND),
    INDEX_Y,
    -INDEX_LENGTH * math.sin(INDEX_BEND) - FINGER / 2 * math.cos(INDEX_BEND),
)
GRIP_BEYOND_PINCH = 0.016


# ----------------------------------------------------------------------------------------------- shapes


def _solid(name: str, geometry: Box | Cylinder | Sphere, pose: Pose = IDENTITY, rgba: Rgba = STEEL) -> Shape:
    """A visual and collision primitive with the grasping friction."""
    return Shape(name, geometry, pose, rgba, friction=FRICTION)


def _decal(name: str, geometry: Box | Cylinder | Mesh, pose: Pose = IDENTITY, rgba: Rgba | None = WHITE) -> Shape:
    """A visual-only shape (paint, labels, covers)."""
    return Shape(name, geometry, pose, rgba, collision=False)


def _at(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Pose:
    return (x, y, z, 0.0, 0.0, 0.0)


def _rod(name: str, radius: float, start: Vec3, end: Vec3, rgba: Rgba, visual_only: bool = False) -> Shape:
    """A cylinder whose axis runs from ``start`` to ``end`` in the link frame."""
    a, b = np.asarray(start, float), np.asarray(end, float)
    d = b - a
    length = float(np.linalg.norm(d))
    pitch = math.acos(max(-1.0, min(1.0, d[2] / length)))
    yaw = math.atan2(d[1], d[0]) if math.hypot(d[0], d[1]) > 1e-12 else 0.0
    mid = (a + b) / 2
    pose = (float(mid[0]), float(mid[1]), float(mid[2]), 0.0, pitch, yaw)
    return (_decal if visual_only else _solid)(name, Cylinder(radius, length), pose, rgba)


def _x_rod(name: str, radius: float, x0: float, x1: float, rgba: Rgba, visual_only: bool = False) -> Shape:
    return _rod(name, radius, (x0, 0, 0), (x1, 0, 0), rgba, visual_only)


def _z_rod(name: str, radius: float, z0: float, z1: float, rgba: Rgba, visual_only: bool = False) -> Shape:
    return _rod(name, radius, (0, 0, z0), (0, 0, z1), rgba, visual_only)


def _markers(half_span: float) -> list[Shape]:
    """A tool's yellow (at -x) and green (at +x) marker spheres, ``half_span`` from O."""
    return [
        _solid("yellow_marker", Sphere(MARKER_RADIUS), _at(-half_span), YELLOW),
        _solid("green_marker", Sphere(MARKER_RADIUS), _at(half_span), GREEN),
    ]


# ---------------------------------------------------------------------------------------------- objects


def _object(name: str, mass: float, shapes: list[Shape], frame: str) -> Model:
    shapes = [replace(s, hydroelastic=OBJECT_CONTACT) if s.collision else s for s in shapes]
    return Model(name, links=[Link("body", mass, shapes)], comment=f"Object frame O = link body: {frame}")


def _screwdriver() -> Model:
    shapes = [
        _x_rod("handle", SCREWDRIVER_HANDLE_RADIUS, *SCREWDRIVER_HANDLE, RED),
        _x_rod("ferrule", 0.011, -0.008, 0.0, BLACK),
        _x_rod("shaft", 0.003, 0.0, 0.10, STEEL),
        *_markers(MARKER_HALF_SPAN["screwdriver"]),
    ]
    return _object("screwdriver", 0.08, shapes, "midway between the marker centres, +x from yellow to green.")


def _wrench() -> Model:
    t = 0.006
    shapes = [_solid("bar", Box((0.14, 0.02, t)))]
    for side, end in ((-1, "yellow_end"), (1, "green_end")):
        shapes.append(_solid(f"{end}_head", Box((0.012, 0.036, t)), _at(side * 0.076)))
        for i, jaw in enumerate((-1, 1)):
            shapes.append(_solid(f"{end}_jaw{i}", Box((0.018, 0.009, t)), _at(side * 0.091, jaw * 0.0135)))
    shapes += _markers(MARKER_HALF_SPAN["wrench"])
    frame = "midway between the marker centres, +x from yellow to green, +z normal to the flat face."
    return _object("wrench", 0.15, shapes, frame)


def write_cover_mesh(folder: Path, name: str, width: float, height: float, texture: str) -> list[Path]:
    """Write ``<name>_cover.obj`` (a ``width`` x ``height`` quad in its plane z = 0, normals +z, the
    image's top row at +y) and its material, whose ``map_Kd`` is ``texture`` (a path relative to
    ``folder``); return both paths."""
    w, h = width, height
    obj, mtl = folder / f"{name}_cover.obj", folder / f"{name}_cover.mtl"
    corners = [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]
    uvs = [(0, 0), (1, 0), (1, 1), (0, 1)]  # OBJ uv (0, 0) is the image's bottom-left corner
    obj.write_text(
        "# Cover quad, generated by drake_grasp.assets.objects.\n"
        f"mtllib {mtl.name}\n"
        + "".join(f"v {x:.6f} {y:.6f} 0\n" for x, y in corners)
        + "".join(f"vt {u} {v}\n" for u, v in uvs)
        + "vn 0 0 1\nusemtl cover\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n"
    )
    mtl.write_text(f"newmtl cover\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nd 1\nillum 1\nmap_Kd {texture}\n")
    return [obj, mtl]


def planar_object(name: str, width: float, height: float, thickness: float, mass: float, cover_mesh: str) -> Model:
    """A book-like object: a box of pages under a textured cover quad (``cover_mesh``, relative to the SDF)."""
    w, h, t = width, height, thickness
    shapes = [
        _solid("pages", Box((w, h, t)), _at(z=-t / 2), PAGES),
        _decal("cover", Mesh(cover_mesh), _at(z=COVER_LIFT), rgba=None),
    ]
    frame = (
        f"centre of the cover face, +x along the width ({w} m, image columns), +y along the height ({h} m)"
        f" from the image bottom row to its top row, +z out of the cover;"
        f" image top-left corner at ({-w / 2}, {h / 2}, {COVER_LIFT})."
    )
    return _object(name, mass, shapes, frame)


def write_planar_object(folder: Path, name: str, image: Path, width: float, height: float,
                        thickness: float = 0.005) -> Path:
    """Register a user's photograph as the cover of a planar object: ``folder/<name>.sdf`` with its
    mesh, material and the image as an 8-bit PNG beside it (cardboard-like density); returns the SDF path."""
    import cv2

    folder.mkdir(parents=True, exist_ok=True)
    pixels = cv2.imread(str(image), cv2.IMREAD_COLOR)  # 8-bit colour: VTK renders some JPEGs as noise
    if pixels is None:
        raise UserError(f"{image}: not a readable image")
    texture = folder / f"{name}_cover.png"
    cv2.imwrite(str(texture), pixels)
    write_cover_mesh(folder, name, width, height, texture.name)
    mass = 700.0 * width * height * thickness
    path = folder / f"{name}.sdf"
    path.write_text(planar_object(name, width, height, thickness, mass, f"{name}_cover.obj").xml())
    return path


def _book(book: str) -> Model:
    w, h = COVER_SIZES[book]
    return planar_object(book, w, h, BOOK_THICKNESS[book], BOOK_MASS[book], f"meshes/{book}_cover.obj")


def _cup() -> Model:
    blue: Rgba = (0.2, 0.4, 0.8, 1.0)
    r, h = CUP_RADIUS, CUP_HALF_HEIGHT
    shapes = [
        _z_rod("wall", r, -h, h, blue),
        # A glazed white lip and rim band (paint, 0.4 mm proud) and the coffee inside the lip: the opening end
        # reads apart from the blue bottom from any side, as a real mug's white glaze does.
        _z_rod("rim_band", 0.0404, 0.038, h, WHITE, visual_only=True),
        _z_rod("lip", 0.0404, h, 0.0505, WHITE, visual_only=True),
        _z_rod("coffee", 0.033, 0.0505, 0.051, (0.2, 0.12, 0.08, 1.0), visual_only=True),
        _solid("handle_top", Box((0.026, 0.012, 0.01)), _at(0.051, z=0.03), blue),
        _solid("handle_bottom", Box((0.026, 0.012, 0.01)), _at(0.051, z=-0.03), blue),
        _solid("handle_grip", Box((0.01, 0.012, 0.07)), _at(0.067), blue),
    ]
    return _object("cup", 0.25, shapes, "on the cup axis at mid-height, +z out of the opening, +x towards the handle.")


def _coke_bottle() -> Model:
    z0 = -COKE_BOTTLE_HALF_HEIGHT
    shapes = [
        _z_rod("body", COKE_BOTTLE_RADIUS, z0, z0 + 0.15, RED),
        _z_rod("label", 0.0335, z0 + 0.05, z0 + 0.11, WHITE, visual_only=True),
        _z_rod("shoulder", 0.024, z0 + 0.15, z0 + 0.17, RED),
        _z_rod("neck", 0.0135, z0 + 0.17, z0 + 0.198, RED),
        _z_rod("cap", 0.0145, z0 + 0.198, z0 + 0.21, (0.6, 0.02, 0.02, 1.0)),
    ]
    return _object("coke_bottle", 0.5, shapes, "bounding-box centre, +z along the axis towards the cap.")


def _pen() -> Model:
    shapes = [
        _x_rod("tip", 0.0022, -PEN_HALF_LENGTH, -0.064, STEEL),
        _x_rod("barrel", PEN_BARREL_RADIUS, -0.064, 0.022, BLUE),
        _x_rod("cap", PEN_CAP_RADIUS, 0.022, PEN_HALF_LENGTH, BLACK),
        _solid("clip", Box((0.035, 0.003, 0.002)), _at(0.047, z=0.007)),
    ]
    return _object("pen", 0.012, shapes, "barrel bounding-box centre, +x from the tip to the cap, clip on +z.")


def _box() -> Model:
    # 11 x 4 x 4 cm: the LWA 4D's gripper (71 mm open; the paper's spread 76 mm) closes across it lying flat
    # even at a class centre's yaw, up to 15 deg off its own (4 cos 17 + 11 sin 17 = 7.0 cm). One bright green
    # print all round, as a carton is: no face goes as dark as the brown table under a dim or raking light, so
    # the segmentation finds the whole box and its centroid where the box is.
    shapes = [_solid("carton", Box(BOX_SIZE), rgba=(0.25, 0.72, 0.3, 1.0))]
    frame = "centre, axes along the edges (11 x 4 x 4 cm); a green carton."
    return _object("box", 0.2, shapes, frame)


def _marker() -> Model:
    shapes = [
        _x_rod("barrel", 0.009, -0.065, 0.025, WHITE),
        _x_rod("end_plug", 0.006, -0.0655, -0.065, BLUE, visual_only=True),
        _x_rod("cap", MARKER_PEN_CAP_RADIUS, 0.025, 0.065, BLACK),
    ]
    return _object("marker", 0.015, shapes, "barrel bounding-box centre, +x from the writing end to the cap.")


def _tape_roll() -> Model:
    """A roll of tape whose wall (11 mm) a gripper can take between a finger in the core and one outside: a ring of
    16 boxes, seen and colliding alike (the camera's depth sees through the core to the bench, as a real roll's)."""
    inner, outer = TAPE_RADII
    middle, segments = (inner + outer) / 2, 16
    chord = 2 * middle * math.tan(math.pi / segments) * 1.08  # the boxes overlap a little: no gap between them
    ring = [Shape(f"wall{k}", Box((outer - inner, chord, TAPE_WIDTH)),
                  (middle * math.cos(a), middle * math.sin(a), 0, 0, 0, a), (0.62, 0.64, 0.68, 1.0))
            for k, a in enumerate(2 * math.pi * np.arange(segments) / segments)]
    return _object("tape_roll", 0.08, ring, "centre of the roll, +z along the roll axis.")


def _bottle_cap() -> Model:
    shapes = [
        _z_rod("cap", 0.015, -BOTTLE_CAP_HALF_HEIGHT, BOTTLE_CAP_HALF_HEIGHT, BLUE),
        _z_rod("logo", 0.011, BOTTLE_CAP_HALF_HEIGHT, 0.0065, WHITE, visual_only=True),
    ]
    # 10 g, not a real cap's 2-3 g: SAP's regularised friction holds a 2 g body on a finger pad it barely touches
    # (0.02 N of weight against a near-zero normal force), so an opened gripper would carry it away.
    return _object("bottle_cap", 0.01, shapes, "bounding-box centre, +z along the axis out of the closed top.")


def _glue_stick() -> Model:
    shapes = [
        _z_rod("tube", 0.012, -0.045, 0.015, WHITE),
        _z_rod("cap", GLUE_STICK_CAP_RADIUS, 0.015, 0.045, PURPLE),
    ]
    return _object("glue_stick", 0.04, shapes, "bounding-box centre, +z along the axis towards the cap.")


# --------------------------------------------------------------------------------------------- fixtures


def _table(name: str, top: tuple[float, float], height: float, top_rgba: Rgba, thickness: float = 0.04,
           hydroelastic: Hydroelastic | None = None) -> Model:
    """A table: a box top whose surface is ``height`` above the floor origin (with ``hydroelastic`` contact
    properties, else point contact), on four square legs."""
    sx, sy = top
    leg, inset = 0.05, 0.06
    shapes = [replace(_solid("top", Box((sx, sy, thickness)), _at(z=height - thickness / 2), top_rgba),
                      hydroelastic=hydroelastic)]
    for i, (ix, iy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        pose = _at(ix * (sx / 2 - inset), iy * (sy / 2 - inset), (height - thickness) / 2)
        shapes.append(_solid(f"leg{i}", Box((leg, leg, height - thickness)), pose, DARK))
    return Model(
        name,
        links=[Link("base", 20.0, shapes)],
        frames=[Frame("top", "base", _at(z=height))],
        comment=f"Fixture: base origin on the floor under the top centre; frame top on the top surface, {height} m up.",
    )


def _floor() -> Model:
    """A 6 m square floor slab whose top surface is the base origin."""
    shape = _solid("slab", Box((6.0, 6.0, 0.05)), _at(z=-0.025), (0.55, 0.56, 0.58, 1.0))
    return Model("floor", links=[Link("base", 100.0, [shape])],
                 comment="Fixture: the floor; base origin on its top surface, z up.")


def _positioner(
    name: str, base: Link, lift: Link, lift_range: tuple[float, float], end: Link, grip: Pose, comment: str,
    stand: Link | None = None,
) -> Model:
    """base -x-> slide_x -y-> slide_y -z-> lift -ball-> end, each child at its parent's origin; frame grip on end.

    ``stand`` (mass and shapes) rides on slide_y: it moves across the floor with x and y, not with z."""
    slide_x = Link("slide_x", 0.01, relative_to=base.name)
    slide_y = Link("slide_y", stand.mass if stand else 0.01, stand.shapes if stand else [], relative_to=slide_x.name)
    lift = replace(lift, relative_to=slide_y.name)
    end = replace(end, relative_to=lift.name)
    links = [base, slide_x, slide_y, lift, end]
    joints = [
        Joint("x", "prismatic", base.name, slide_x.name, (1, 0, 0), -SLIDE_RANGE, SLIDE_RANGE),
        Joint("y", "prismatic", slide_x.name, slide_y.name, (0, 1, 0), -SLIDE_RANGE, SLIDE_RANGE),
        Joint("z", "prismatic", slide_y.name, lift.name, (0, 0, 1), *lift_range),
        Joint("ball", "ball", lift.name, end.name),
    ]
    return Model(
        name,
        links,
        joints,
        frames=[Frame("grip", end.name, grip)],
        filters=[CollisionFilter(f"{name}_self", [link.name for link in links])],
        comment=comment,
    )


def _tripod() -> Model:
    hub, reach, leg_radius = 0.45, 0.3, 0.012
    feet = [(reach * math.cos(a), reach * math.sin(a), leg_radius) for a in (0, 2 * math.pi / 3, 4 * math.pi / 3)]
    legs = [_rod(f"leg{i}", leg_radius, (0, 0, hub), foot, DARK) for i, foot in enumerate(feet)]
    stand = Link("stand", 3.0, [*legs, _z_rod("hub", 0.03, hub - 0.02, hub + 0.02, BLACK)])
    column = Link("column", 0.4, [_z_rod("column", 0.012, -0.5, 0.0, STEEL)])
    head_shapes = [
        _solid("ball", Sphere(0.02), rgba=BLACK),
        _solid("clamp", Box((0.035, 0.035, 0.014)), _at(z=0.027), DARK),
    ]
    comment = ("Positioner: joints x, y, z put the column top (head origin) in base (the legs move with x, y);"
               " ball turns head; weld at grip.")
    return _positioner("tripod", Link("base", 0.01), column, (0.3, 1.6), Link("head", 0.15, head_shapes), _at(z=0.05),
                       comment, stand)


def _hand_shapes() -> list[Shape]:
    """Forearm, palm, four fingers and a thumb in the palm frame (see the module docstring)."""
    shapes = [
        _x_rod("forearm", 0.027, -0.25, 0.0, SKIN),
        _solid("palm", Box((0.09, 0.08, 0.025)), _at(0.045), SKIN),
    ]
    finger = Box((INDEX_LENGTH, FINGER, FINGER))
    cx, cz = KNUCKLE_X + INDEX_LENGTH / 2 * math.cos(INDEX_BEND), -INDEX_LENGTH / 2 * math.sin(INDEX_BEND)
    for name, y in (("index", INDEX_Y), ("middle", INDEX_Y - 0.0185)):
        shapes.append(_solid(name, finger, (cx, y, cz, 0, INDEX_BEND, 0), SKIN))
    for name, y in (("ring", -0.0095), ("little", -0.028)):
        shapes.append(_solid(f"{name}_base", Box((0.04, FINGER, FINGER)), _at(KNUCKLE_X + 0.02, y), SKIN))
        tip = _at(KNUCKLE_X + 0.04 - FINGER / 2, y, -0.015)
        shapes.append(_solid(f"{name}_tip", Box((FINGER, FINGER, 0.03)), tip, SKIN))
    thumb_radius = 0.0095
    thumb_joint = (0.075, 0.05, -0.032)
    thumb_tip = (PINCH[0], PINCH[1], PINCH[2] - thumb_radius + 0.001)  # presses 1 mm into the index pad
    shapes.append(_rod("thumb_base", 0.011, (0.02, 0.035, -0.012), thumb_joint, SKIN))
    shapes.append(_rod("thumb_tip", thumb_radius, thumb_joint, thumb_tip, SKIN))
    return shapes


def _hand() -> Model:
    grip = _at(PINCH[0] + GRIP_BEYOND_PINCH, PINCH[1], PINCH[2])
    comment = (
        "Positioner: joints x, y, z put the wrist (palm origin) in base; ball turns palm (+x to the fingers,"
        " +y to the thumb, +z back of the hand); weld objects at grip, 1.6 cm beyond the thumb/index pinch point."
    )
    palm = Link("palm", 1.5, _hand_shapes())
    return _positioner("hand", Link("base", 1.0), Link("lift", 0.01), (0.3, 1.8), palm, grip, comment)


MODEL_BUILDERS: dict[str, Callable[[], Model]] = {
    "screwdriver": _screwdriver,
    "wrench": _wrench,
    "sticker_book": lambda: _book("sticker_book"),
    "cartoon_book": lambda: _book("cartoon_book"),
    "cup": _cup,
    "coke_bottle": _coke_bottle,
    "pen": _pen,
    "box": _box,
    "marker": _marker,
    "tape_roll": _tape_roll,
    "bottle_cap": _bottle_cap,
    "glue_stick": _glue_stick,
}
FIXTURES: dict[str, Callable[[], Model]] = {
    "floor": _floor,
    "table": lambda: _table("table", TABLE_TOP[:2], 0.72, (0.62, 0.45, 0.28, 1.0), TABLE_TOP[2]),
    # its top compliant hydroelastic, a rubber mat's modulus: an object with hydroelastic contact (the shipped ones,
    # rigid; a user's SDF that says so) rests on it with a contact patch; on point contact (box on box, one point a
    # pair) a user's flat block sank 15 mm into it
    "bench": lambda: _table("bench", (0.60, 0.90), 0.75, (0.75, 0.75, 0.72, 1.0),
                            hydroelastic=Hydroelastic(modulus=1e7, dissipation=5.0)),
    "tripod": _tripod,
    "hand": _hand,
}


def write_objects(sdf_root: Path) -> list[Path]:
    """Write every object and fixture SDF (and the book cover meshes) under ``sdf_root/objects``."""
    folder = Path(sdf_root) / "objects"
    meshes = folder / "meshes"
    meshes.mkdir(parents=True, exist_ok=True)
    written = [path for book, (w, h) in COVER_SIZES.items()
               for path in write_cover_mesh(meshes, book, w, h, f"../../textures/{cover_texture(book)}")]
    for name, build in {**MODEL_BUILDERS, **FIXTURES}.items():
        path = folder / f"{name}.sdf"
        path.write_text(build().xml())
        written.append(path)
    return written
