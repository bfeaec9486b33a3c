"""The demonstrations a teacher gives: where the gripper goes on each object for each grasp type, and
where a holder (tripod clamp or human hand) takes the object so that the two never meet.

In the paper a person places the gripper by hand and the system records X_BO (vision) and X_BG (the
wrist's kinematics). Here the demonstrated gripper placement X_OG_demo is this table; ``teach`` moves the
arm there with IK, then records X_BO from vision and X_BG from forward kinematics of the joints reached,
so a taught grasp carries the same errors a real teaching session would.

Gripper frame G: +x approach (palm to finger tips), +y closing direction. Object frames: see
``drake_grasp/assets/objects.py`` (tools: x from the yellow to the green marker; the wrench's z faces the
camera, the screwdriver's z is "up"; books: O on the cover, z out of it).
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_grasp.catalogue import BOOK_THICKNESS, COVER_SIZES

_X, _Y, _Z = np.eye(3)


def _frame(approach: np.ndarray, closing: np.ndarray, p_OG: tuple[float, float, float]) -> RigidTransform:
    R_OG = RotationMatrix(np.column_stack([approach, closing, np.cross(approach, closing)]))
    return RigidTransform(R_OG, p_OG)


def _book_side(name: str) -> RigidTransform:
    width, _ = COVER_SIZES[name]
    # Into the book from its +x edge, fingers across the thickness, 2.5 cm in from the edge.
    return _frame(-_X, _Z, (width / 2 - 0.025, 0.0, -BOOK_THICKNESS[name] / 2))


# (object, grasp) -> X_OG_demo
DEMONSTRATIONS: dict[tuple[str, str], RigidTransform] = {
    # Down onto the wrench's face, across its 2 cm bar, at its centre of mass (pinched on its edges, the bar
    # would otherwise swing about the closing axis).
    ("wrench", "top"): _frame(-_Z, _Y, (0.0, 0.0, 0.0)),
    # From the side of the bar, across its 6 mm thickness: the way a hand takes a wrench.
    ("wrench", "side"): _frame(-_Y, _Z, (-0.02, 0.0, 0.0)),
    # From above onto the handle ("the top of its base"), across the handle, near the centre of mass.
    ("screwdriver", "top"): _frame(-_Z, _Y, (-0.035, 0.0, 0.0)),
    ("sticker_book", "side"): _book_side("sticker_book"),
    ("cartoon_book", "side"): _book_side("cartoon_book"),
}

# Where a holder's grip frame H sits on the object (X_OH), per holder: the end away from the demonstrated
# grasp, clear of the markers (a book: 3 cm in from its -x edge, at mid-thickness).
_ENDS: dict[str, RigidTransform] = {
    book: RigidTransform([-COVER_SIZES[book][0] / 2 + 0.03, 0.0, -BOOK_THICKNESS[book] / 2])
    for book in ("sticker_book", "cartoon_book")
}
HOLD_POINTS: dict[str, dict[str, RigidTransform]] = {
    # The tripod's clamp under the bar between the grasps and the green marker, clear of both.
    "tripod": {**_ENDS, "wrench": RigidTransform([0.04, 0.0, 0.0]),
               # Under the shaft near the tip end, the head below the tool.
               "screwdriver": RigidTransform([0.06, 0.0, 0.0])},
    # Pinched at the green end's jaws, the hand beyond the end, so the bar and both markers stay in view.
    "hand": {**_ENDS, "wrench": RigidTransform(RotationMatrix.MakeZRotation(np.pi), [0.08, 0.0, 0.0]),
             # Pinched across the shaft near the tip end, the fingers across the tool.
             "screwdriver": RigidTransform(RotationMatrix.MakeYRotation(np.pi / 2), [0.06, 0.0, 0.0])},
}
