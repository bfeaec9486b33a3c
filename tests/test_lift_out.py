"""Taking a held object out of its holder: the carried object swept against what the camera saw, the ways out
ranked by it, and a person's pinch from above that a straight lift would drag the screwdriver through."""

import numpy as np
import pytest
from helpers import planning_for
from pydrake.geometry import Box, Capsule, Cylinder, Sphere
from pydrake.math import RigidTransform, RotationMatrix

from drake_grasp.grasping.targets import GraspTarget
from drake_grasp.perception.obstacles import ObstacleBox, PerceivedWorld
from drake_grasp.pipelines.trained_grasp.trial import MOTION, trial_rig, withdrawal
from drake_grasp.planning.grasp_motion import withdrawals
from drake_grasp.planning.ik import plant_positions
from drake_grasp.planning.world import _shape_points, swept_clearance


@pytest.mark.parametrize("shape", [Sphere(0.014), Box(0.04, 0.02, 0.01), Cylinder(0.012, 0.09), Capsule(0.01, 0.05)])
def test_surface_points_lie_on_the_shape_and_cover_it(shape):
    points = _shape_points(shape, 0.01)
    if isinstance(shape, Sphere):
        on = np.linalg.norm(points, axis=1) - shape.radius()
    elif isinstance(shape, Box):
        on = np.max(np.abs(points) / (np.array(shape.size()) / 2), axis=1) - 1.0
    elif isinstance(shape, Cylinder):
        side = np.hypot(points[:, 0], points[:, 1])
        on = np.where(np.isclose(np.abs(points[:, 2]), shape.length() / 2), np.maximum(side - shape.radius(), 0.0),
                      side - shape.radius())
    else:
        axial = np.clip(points[:, 2], -shape.length() / 2, shape.length() / 2)
        on = np.linalg.norm(points - np.column_stack([0 * axial, 0 * axial, axial]), axis=1) - shape.radius()
    assert np.abs(on).max() < 1e-9
    extent = np.ptp(points, axis=0)  # reaches every side, to within the spacing
    assert np.all(extent <= _extent(shape) + 1e-9) and np.all(extent > _extent(shape) - 0.01)


def _extent(shape) -> np.ndarray:
    if isinstance(shape, Sphere):
        return np.full(3, 2 * shape.radius())
    if isinstance(shape, Box):
        return np.array(shape.size())
    if isinstance(shape, Capsule):
        return np.array([2 * shape.radius(), 2 * shape.radius(), shape.length() + 2 * shape.radius()])
    return np.array([2 * shape.radius(), 2 * shape.radius(), shape.length()])


@pytest.fixture(scope="module")
def screwdriver_scene():
    """A screwdriver at a known pose in a planning scene of the hand rig: (station, scene, instance, X_WO)."""
    rig = trial_rig("hand", "screwdriver")
    station = rig.station
    scene = station.diagram.CreateDefaultContext()
    X_WO = RigidTransform([0.6, 0.2, 1.0])
    body = station.holds[0].object.body()
    station.plant.SetFreeBodyPose(station.plant_context(scene), body,
                                  X_WO @ station.holds[0].object.GetFixedPoseInBodyFrame().inverse())
    yield station, scene, rig.instances[0], X_WO
    planning_for(station).use_world(None)


def test_the_carried_object_is_swept_against_the_boxes_the_camera_saw(screwdriver_scene):
    """A box 6 cm beside the screwdriver's middle (the ferrule, 1.1 cm in radius): moving towards it the
    clearance falls from about 4 cm to inside it; moving away it rises to ``reach``; without boxes nothing
    is near."""
    station, scene, instance, X_WO = screwdriver_scene
    box = ObstacleBox(X_WO.translation() + [0.0, 0.06, 0.0], np.full(3, 0.02))
    steps = np.linspace(0.0, 1.0, 7)[:, None]
    planning_for(station).use_world(PerceivedWorld([], frozenset()))
    assert np.all(swept_clearance(planning_for(station), plant_positions(station, scene), instance, [steps * [0.0, 0.06, 0.0]], reach=0.05)[0] == 0.05)
    planning_for(station).use_world(PerceivedWorld([box], frozenset()))
    toward, away = swept_clearance(planning_for(station), plant_positions(station, scene), instance, [steps * [0.0, 0.06, 0.0], steps * [0.0, -0.06, 0.0]],
                                   reach=0.05)
    assert toward[0] == pytest.approx(0.06 - 0.01 - 0.011, abs=0.003)
    assert np.all(np.diff(toward) < 0) and toward[-1] < -0.005
    assert away[0] == toward[0] and np.all(np.diff(away) >= 0) and away[-1] == 0.05


def test_a_hold_from_above_is_left_down_and_out_not_lifted_through(screwdriver_scene):
    """Boxes where a hand holds the screwdriver from above and beside it (+y, higher up): the way out ranked
    first keeps the screwdriver clear of them along the withdrawal and the lift after it, which a straight
    lift would not."""
    station, scene, instance, X_WO = screwdriver_scene
    p_WO = X_WO.translation()
    hand = [ObstacleBox(p_WO + [dx, dy, dz], np.full(3, 0.02)) for dx in (-0.04, -0.02, 0.0, 0.02, 0.04)
            for dy, dz in ((0.04, 0.04), (0.04, 0.06), (0.02, 0.06), (0.0, 0.06), (0.04, 0.08))]
    planning_for(station).use_world(PerceivedWorld(hand, frozenset()))
    X_WG = RigidTransform(RotationMatrix.MakeXRotation(np.pi), p_WO)
    target = GraspTarget("left", X_WG, X_WG, instance, withdraw_W=withdrawal(p_WO, hand))
    assert target.withdraw_W[2] < 0  # down and out
    best = withdrawals(planning_for(station), plant_positions(station, scene), target, MOTION)[0]
    lift = np.array([best[0], best[1], MOTION.lift_height])
    path = np.vstack([np.linspace(0, 1, 8)[:, None] * best, best + np.linspace(0, 1, 12)[:, None] * (lift - best)])
    straight = np.linspace(0, 1, 12)[:, None] * [0.0, 0.0, MOTION.lift_height]
    cleared, lifted = swept_clearance(planning_for(station), plant_positions(station, scene), instance, [path, straight], reach=0.05)
    assert cleared.min() > 0.005
    assert lifted.min() < 0.0


def test_a_screwdriver_pinched_from_above_comes_out_of_the_fingers_aligned():
    """A person holds the screwdriver from above, fingers pointing down and towards the robot (a hold that a
    sideways withdrawal and a straight lift dragged through the index finger, 30 deg off): the left arm takes
    it, withdraws it down and out, and it stays within the tolerance of its taught grasp."""
    from pydrake.math import RigidTransform, RotationMatrix

    from drake_grasp.pipelines.trained_grasp.experiment import shipped_grasps
    from drake_grasp.pipelines.trained_grasp.trial import (
        TaughtObject,
        TaughtTask,
        TrialRun,
        pose_holder,
        score_hold,
        search_looks,
    )
    from drake_grasp.planning.planner import Mode

    rig = trial_rig("hand", "screwdriver")
    station, hold = rig.station, rig.station.holds[0]
    taught = shipped_grasps()[("screwdriver", "top", "left")]
    R_WH = np.column_stack([[-0.65, 0.11, -0.75], [0.63, -0.46, -0.62], [-0.41, -0.88, 0.23]])
    u, _, vt = np.linalg.svd(R_WH)
    X_WO = RigidTransform(RotationMatrix(u @ vt), [0.577, 0.139, 1.048]) @ hold.X_HO
    trial = TrialRun(rig.trial, (271828, 79))
    pose_holder(station, station.plant_context(trial.context), X_WO)
    trial.set_task(TaughtTask.told([TaughtObject({"left": taught}, rig.method.symmetry, rig.instances[0])]))
    outcome = trial.run(station.robots["pr2"].home, search_looks(station))
    assert outcome.status.mode == Mode.DONE, outcome.unfinished()
    result, reason, *_ = score_hold(station, trial.context, 0, "left", X_WO, taught.X_OG, rig.method.symmetry,
                                    outcome)
    assert result == "success", reason
