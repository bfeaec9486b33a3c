"""The pose-class pipeline: perception geometry, the class-centre grasp transform, the design and one trial."""

import json
from collections import Counter

import numpy as np
import pytest
import torch
from helpers import planning_for
from pydrake.math import RigidTransform, RotationMatrix

from drake_grasp.catalogue import REST_HEIGHT
from drake_grasp.grasping.targets import GraspTargets, PlanFailure, PlanRequest
from drake_grasp.grasping.transforms import top_down
from drake_grasp.perception.detections import PoseClassDetection, SceneDetection
from drake_grasp.perception.pose_classifier import bearing_deg, world_yaw
from drake_grasp.pipelines.pose_class import trial as pc
from drake_grasp.pipelines.pose_class.experiment import paper_design, summarise
from drake_grasp.planning import grasp_motion
from drake_grasp.planning.ik import IkOptions, posture_indices, solve_arm_ik
from drake_grasp.planning.trajectory import ToolMotionOptions, TrajectoryResult


def test_a_class_yaw_is_the_world_yaw_at_the_reference_and_turns_with_the_line_of_sight():
    p_WC = np.array([0.0, 1.0, 1.0])
    reference = np.array([0.0, 0.0, 0.7])
    assert world_yaw(40.0, p_WC, reference, reference) == pytest.approx(40.0)
    # 0.5 m to the side the camera looks 26.6 deg further round, and so does what it calls 40 deg.
    p = np.array([0.5, 0.0, 0.7])
    assert world_yaw(40.0, p_WC, p, reference) == pytest.approx(40.0 + bearing_deg(p_WC, p) + 90.0)
    assert bearing_deg(p_WC, p) + 90.0 == pytest.approx(np.degrees(np.arctan2(0.5, 1.0)))


def test_top_down_closes_across_the_objects_long_axis():
    for yaw in np.radians([0.0, 30.0, 125.0, -80.0]):
        R = top_down(yaw, closing="across").matrix()
        np.testing.assert_allclose(R[:, 0], [0, 0, -1], atol=1e-12)  # approach straight down
        assert abs(R[:, 1] @ [np.cos(yaw), np.sin(yaw), 0.0]) < 1e-12  # closing across the axis
        assert np.linalg.det(R) == pytest.approx(1.0)


def _request(objects: list[PoseClassDetection], station) -> PlanRequest:
    q = station.plant.GetPositions(station.plant.CreateDefaultContext(), station.robots[pc.ROBOT].model)
    return PlanRequest([SceneDetection(True, 1.0, objects=objects)], q, station.robots[pc.ROBOT].home, None, None, 0.0)


@pytest.fixture(scope="module")
def station():
    return pc.pose_class_station()


def test_the_grasp_transform_takes_the_tasks_object_at_its_class_yaw_and_puts_its_centre_down(station):
    X_WT = pc.table_top(station, station.diagram.CreateDefaultContext())
    transform = pc.PoseClassGraspTransform(planning_for(station), X_WT)
    yaw = np.radians(75.0)
    p_WO = X_WT @ np.array([0.12, 0.05, REST_HEIGHT["screwdriver"]])
    pen = PoseClassDetection(True, 0.9, object="pen", pose_class=20, yaw=0.3, p_WO=X_WT @ np.array([0.2, -0.1, 0.006]))
    screwdriver = PoseClassDetection(True, 0.8, object="screwdriver", pose_class=8, yaw=yaw, p_WO=p_WO)
    destination = X_WT @ np.array([*pc.DESTINATION_T, 0.0])
    targets = transform.targets(_request([pen, screwdriver], station), pc.PoseClassTask("screwdriver", destination))
    assert isinstance(targets, GraspTargets)
    alternatives = targets.objects[0]
    assert len(alternatives) == 4  # the handle's middle, then its front; either way round: the gripper is symmetric
    for k, alternative in enumerate(alternatives):
        target = alternative[pc.ARM]
        assert target.object == "screwdriver"
        # At the handle, along the class yaw from the centre perception found, closing across the axis.
        handle = p_WO[:2] + pc.GRASP_X["screwdriver"][k // 2] * np.array([np.cos(yaw), np.sin(yaw)])
        np.testing.assert_allclose(target.X_WG.translation()[:2], handle)
        assert target.X_WG.translation()[2] == pytest.approx(X_WT.translation()[2] + pc.GRASP_HEIGHT_MIN)
        assert abs(target.X_WG.rotation().matrix()[:, 1] @ [np.cos(yaw), np.sin(yaw), 0.0]) < 1e-9
        # The object's centre, held that far from the handle, lands on the destination, whichever way turned.
        assert len(target.X_WG_places) == len(pc.PLACE_TURNS_DEG)
        for X_WG_place, turn in zip(target.X_WG_places, np.radians(pc.PLACE_TURNS_DEG)):
            R_turn = RotationMatrix.MakeZRotation(turn)
            landed = X_WG_place.translation() - R_turn @ np.append(handle - p_WO[:2], 0.0)
            np.testing.assert_allclose(landed[:2], destination[:2], atol=1e-12)
            np.testing.assert_allclose(X_WG_place.rotation().matrix(), (R_turn @ target.X_WG.rotation()).matrix())
        assert target.close_width == pytest.approx(pc.GRIP_WIDTH["screwdriver"] - pc.SQUEEZE_DEFAULT)
    # The pen, as perception saw it, is an obstacle in the planning scene; the unseen objects are parked.
    scene = station.plant.CreateDefaultContext()
    station.plant.SetPositions(scene, targets.q_plant)
    body = station.plant.GetBodyByName("body", station.plant.GetModelInstanceByName("pen"))
    np.testing.assert_allclose(body.EvalPoseInWorld(scene).translation()[:2], pen.p_WO[:2], atol=1e-9)
    cup = station.plant.GetBodyByName("body", station.plant.GetModelInstanceByName("cup"))
    assert np.linalg.norm(cup.EvalPoseInWorld(scene).translation() - X_WT.translation()) > 1.0


def test_the_object_is_put_down_only_at_turns_clear_of_the_objects_seen(station):
    X_WT = pc.table_top(station, station.diagram.CreateDefaultContext())
    transform = pc.PoseClassGraspTransform(planning_for(station), X_WT)
    destination = X_WT @ np.array([*pc.DESTINATION_T, 0.0])
    box = PoseClassDetection(True, 0.9, object="box", pose_class=0, yaw=0.0, p_WO=X_WT @ np.array([0.15, 0.1, 0.02]))
    # A screwdriver lying along y 9 cm beside the destination: the box (6 cm each way, its yaw and the
    # screwdriver's known to 15 deg) fits only along y.
    beside = PoseClassDetection(True, 0.8, object="screwdriver", pose_class=0, yaw=np.pi / 2,
                                p_WO=destination + [0.09, 0.0, 0.014])
    targets = transform.targets(_request([box, beside], station), pc.PoseClassTask("box", destination))
    assert isinstance(targets, GraspTargets)
    for alternative in targets.objects[0]:
        places = alternative[pc.ARM].X_WG_places
        assert 0 < len(places) < len(pc.PLACE_TURNS_DEG)
        for X_WG_place in places:
            closing = X_WG_place.rotation().matrix()[:2, 1]  # the fingers close across the box's axis
            assert abs(closing[0]) == pytest.approx(1.0)  # the box's axis along y
    # One lying on the destination takes it whatever the turn: reported, not put down on it.
    on_it = PoseClassDetection(True, 0.8, object="pen", pose_class=0, yaw=0.4, p_WO=destination + [0.0, 0.0, 0.006])
    failure = transform.targets(_request([box, on_it], station), pc.PoseClassTask("box", destination))
    assert isinstance(failure, PlanFailure) and failure.outcome == "unreachable" and "taken" in failure.reason


def test_a_carry_the_tool_cannot_make_in_a_straight_line_goes_through_joint_space(station, monkeypatch):
    X_WT = pc.table_top(station, station.diagram.CreateDefaultContext())
    box = PoseClassDetection(True, 0.9, object="box", pose_class=1, yaw=np.radians(244.3),
                             p_WO=X_WT @ np.array([0.271, 0.016, 0.02]))
    destination = X_WT @ np.array([*pc.DESTINATION_T, 0.0])
    targets = pc.PoseClassGraspTransform(planning_for(station), X_WT).targets(_request([box], station),
                                                                pc.PoseClassTask("box", destination))
    target = targets.objects[0][0][pc.ARM]
    X_WG_lift = RigidTransform(target.X_WG.rotation(), target.X_WG.translation() + [0, 0, pc.MOTION.lift_height])
    lifted = solve_arm_ik(planning_for(station), targets.q_plant, (pc.ROBOT, pc.ARM), X_WG_lift, IkOptions(restarts=2))
    assert lifted.success
    # The tool's straight line across fails (seed 2027 trial 117: the arm could not keep the tool on it).
    straight = grasp_motion.straight_line_tool_motion
    lines = []

    def line_across_fails(station_, scene, robot, arm, q_start, X_WG_end, steps, options=None):
        lines.append(steps)
        if steps == pc.MOTION.carry_steps:
            return TrajectoryResult(False, None, 0.0, 0.0, np.inf, "IK failed at step 4/12")
        return straight(station_, scene, robot, arm, q_start, X_WG_end, steps, options)

    monkeypatch.setattr(grasp_motion, "straight_line_tool_motion", line_across_fails)
    motion = ToolMotionOptions(ik=IkOptions(restarts=0, min_distance=pc.MOTION.approach_clearance,
                                            allow_contact=("box",), orientation=pc.MOTION.ik_orientation),
                               tool_speed=pc.MOTION.tool_speed)  # as plan_grasp_motion's
    for X_WG_place in target.X_WG_places:  # as the grasp motion tries them
        lines.clear()
        carry = grasp_motion._carry(planning_for(station), targets.q_plant, pc.ROBOT, pc.ARM, lifted.q, X_WG_place,
                                    pc.MOTION, motion)
        if not isinstance(carry, PlanFailure):
            break
    assert not isinstance(carry, PlanFailure), carry
    assert lines == [pc.MOTION.carry_steps, pc.MOTION.steps]  # the line across tried, then the way down
    np.testing.assert_allclose(carry.value(carry.start_time()).ravel(), lifted.q, atol=1e-6)
    np.testing.assert_allclose(carry.EvalDerivative(carry.start_time()).ravel(), 0.0, atol=1e-9)
    context = station.plant.CreateDefaultContext()
    q = targets.q_plant.copy()
    q[posture_indices(station, pc.ROBOT)] = carry.value(carry.end_time()).ravel()
    station.plant.SetPositions(context, q)
    X_WG_end = station.plant.GetFrameByName("arm_gripper_tool_frame").CalcPoseInWorld(context)
    np.testing.assert_allclose(X_WG_end.translation(), X_WG_place.translation(), atol=2e-3)


def test_footprint_distance_is_the_gap_between_capsules():
    from shapely.geometry import MultiLineString

    a = (MultiLineString([[(0.0, 0.0), (1.0, 0.0)]]), 0.1)
    assert pc.footprint_distance(a, (MultiLineString([[(0.5, 0.5), (0.5, 1.0)]]), 0.1)) == pytest.approx(0.3)
    assert pc.footprint_distance(a, (MultiLineString([[(0.5, -0.5), (0.5, 0.5)]]), 0.1)) == pytest.approx(-0.2)
    assert pc.footprint_distance(a, (MultiLineString([[(1.5, 0.0), (1.5, 0.0)]]), 0.05)) == pytest.approx(0.35)


def test_a_footprint_fans_over_the_yaw_its_class_leaves_open():
    """A pen seen along x: its footprint reaches a point 3 cm off its axis at its end (a 15 deg turn puts its
    end 1.8 cm over), which its bare axis misses by 3 cm less its radius."""
    from shapely.geometry import MultiLineString

    pen = PoseClassDetection(True, 0.9, object="pen", pose_class=0, yaw=0.0, p_WO=np.zeros(3))
    point = (MultiLineString([[(pc.HALF_LENGTH["pen"], 0.03), (pc.HALF_LENGTH["pen"], 0.03)]]), 0.0)
    bare = pc.footprint_distance(pc.footprint(pen, spread=0.0), point)
    fanned = pc.footprint_distance(pc.footprint(pen), point)
    assert bare == pytest.approx(0.03 - pc.GRIP_WIDTH["pen"] / 2)
    assert fanned == pytest.approx(bare - pc.HALF_LENGTH["pen"] * np.sin(pc.YAW_SPREAD), abs=1e-3)


def test_an_object_no_segment_was_classified_as_is_a_recognition_failure(station):
    X_WT = pc.table_top(station, station.diagram.CreateDefaultContext())
    transform = pc.PoseClassGraspTransform(planning_for(station), X_WT)
    box = PoseClassDetection(True, 0.9, object="box", pose_class=2, yaw=0.3, p_WO=X_WT @ np.array([0.1, 0.0, 0.025]))
    failure = transform.targets(_request([box], station), pc.PoseClassTask("pen", np.zeros(3)))
    assert isinstance(failure, PlanFailure) and failure.outcome == "not_recognised" and "box" in failure.reason


def test_the_design_is_table_ii():
    design = paper_design()
    assert len(design) == 180
    counts = Counter((s.object, s.scene) for s in design)
    assert all(counts[(o, "single")] == 36 and counts[(o, "three")] == 24 for o in pc.TABLE_II_OBJECTS)
    singles = sorted(s.yaw_deg for s in design if s.object == "pen" and s.scene == "single")
    assert singles == [10.0 * k for k in range(36)]  # 10 deg steps round the circle
    assert {s.illumination for s in design} == {"sunset_raking", "overhead_dim_cool", "mixed"}
    assert Counter(s.object for s in design[:9]) == Counter({o: 3 for o in pc.TABLE_II_OBJECTS})


def test_scenes_keep_the_objects_apart_on_the_free_area(station):
    X_WT = pc.table_top(station, station.diagram.CreateDefaultContext())
    p_WC = station.camera_model(pc.CAMERA, station.diagram.CreateDefaultContext()).X_WC.translation()
    spec = paper_design()[0]
    for k in range(20):
        scene = pc.sample_scene(np.random.default_rng(k), pc.PoseTrialSpec(k, "pen", "three", 40.0, "mixed"), p_WC, X_WT)
        assert list(scene)[0] == "pen" and len(scene) == 3
        spots = {n: xy for n, (_, xy) in scene.items()}
        for a in spots:
            assert pc.FREE_AREA[0][0] <= spots[a][0] <= pc.FREE_AREA[0][1]
            for b in spots:
                if a < b:
                    assert np.linalg.norm(spots[a] - spots[b]) >= pc.HALF_LENGTH[a] + pc.HALF_LENGTH[b]
    assert spec.scene == "single"


def test_the_report_counts_recognition_and_grasp_failures_apart(tmp_path):
    base = {"scenario": "lwa4d_table", "sensing": "realistic", "illumination": "mixed", "reason": "",
            "perception_s": 0.02, "planning_s": 0.2, "wall_time_s": 10.0, "estimate_error_mm": 3.0,
            "estimate_error_deg": 4.0, "place_error_mm": 5.0}
    records = [{**base, "trial": 0, "object": "box", "scene": "single", "outcome": "success", "recognition": "correct"},
               {**base, "trial": 1, "object": "box", "scene": "three", "outcome": "misplaced",
                "recognition": "wrong_class"},
               {**base, "trial": 2, "object": "pen", "scene": "single", "outcome": "dropped", "recognition": "correct"},
               {**base, "trial": 3, "object": "pen", "scene": "single", "outcome": "success",
                "recognition": "wrong_class"}]
    fields, body = summarise(records, tmp_path)
    rows = {t["object"]: t for t in fields["table_ii"]}
    assert rows["box"]["recognition_failures"] == 1 and rows["box"]["grasp_failures"] == 1
    assert rows["box"]["grasp_failures_recognised"] == 0
    assert rows["pen"]["recognition_failures"] == 1 and rows["pen"]["grasp_failures"] == 1
    assert rows["pen"]["grasp_failures_recognised"] == 1
    assert fields["successes"] == 2 and fields["trials"] == 4
    assert {"object", "grasp", "scenario", "arm", "trials", "successes"} <= set(fields["rows"][0])
    assert "Table II" in body and (tmp_path / "successes.png").is_file()
    assert "test1" not in fields  # no Table I without a database evaluated beside the records
    table_i = {"seed": 5, "classes": 44, "test1": {"images": 1980, "error_rate": 0.1}, "test2": {"images": 924,
               "error_rate": 0.02}, "per_object": [{"object": "box", "classes": 6, "test1_images": 270,
                                                    "test1_error_rate": 0.1, "test2_images": 126, "test2_error_rate": 0.0}]}
    (tmp_path / "table1.json").write_text(json.dumps(table_i))
    fields, body = summarise(records, tmp_path)
    assert fields["test1"]["error_rate"] == 0.1 and fields["classes"] == 44 and "Table I" in body


def test_a_trial_segments_classifies_picks_and_places_the_box():
    """One trial end to end: rendered under a test light, segmented, classified by the shipped MPCNN,
    grasped, carried and put down by the LWA 4D in a MultibodyPlant."""
    result = pc.run_trial(pc.PoseTrialSpec(0, "box", "single", 50.0, "overhead_dim_cool"), seed=3)
    record = result.record()
    assert record["recognition"] in ("correct", "wrong_class", "not_found")
    assert record["predicted_class"] is not None, record
    assert record["outcome"] == "success", record
    assert record["place_error_mm"] <= 1000 * pc.PLACE_TOLERANCE
    assert record["estimate_error_mm"] < 15.0


class _Says(torch.nn.Module):
    """A stand-in MPCNN that names one class whatever it sees."""

    def __init__(self, index: int):
        super().__init__()
        self.index = index

    def forward(self, crops):
        logits = torch.zeros(len(crops), 44)
        logits[:, self.index] = 10.0
        return logits


def test_the_classifier_finds_an_object_by_its_coloured_part_and_which_end_is_which():
    """A synthetic pen seen straight down from 1 m: a blue barrel and a red cap along +x. Its class (the pen's,
    spanning 180 deg) says only the axis; the barrel's side of the segment's centroid says which way x points,
    and the barrel's centroid where the pen's centre is."""
    from drake_grasp.perception.camera import CameraModel
    from drake_grasp.perception.pose_classes import pose_classes
    from drake_grasp.perception.pose_classifier import ObjectModel, PoseClassifier
    from drake_grasp.perception.segmentation import ColourDictionary

    camera = CameraModel(640, 480, 600.0, 600.0, 319.5, 239.5,
                         X_WC=RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0.0, 0.0, 1.0]))
    table, blue, red = (120, 110, 100), (30, 60, 200), (200, 40, 30)
    rgb = np.zeros((480, 640, 3), np.uint8)
    rgb[:] = table
    # O at the image centre; barrel from x = -6 cm to +2 cm, cap from +2 to +7 cm (600 px/m at 1 m), 12 px wide.
    u = lambda x: int(round(319.5 + 600 * x))  # noqa: E731  (x in W is +u in this image)
    rgb[234:246, u(-0.06):u(0.02)] = blue
    rgb[234:246, u(0.02):u(0.07)] = red
    dictionary = ColourDictionary.fit([rgb[234:246, u(-0.06):u(0.07)]], [np.full((50, 50, 3), table, np.uint8)],
                                      m=6, seed=0)
    pen = next(c.index for c in pose_classes() if c.object == "pen" and c.yaw_centre_deg == 165.0)
    model = ObjectModel(0.0, segment_x=0.006, part_x=-0.02, part_channel=2, part_share=0.45, orient_by_part=True)
    classifier = PoseClassifier(dictionary, _Says(pen), camera, 0.0, np.zeros(3),
                                {name: ObjectModel(0.0) for name in pc.POSE_CLASS_OBJECTS} | {"pen": model})
    found = classifier.estimate(rgb).of("pen")
    assert found is not None and found.details["located_by"] == "part"
    # The class centre's yaw, 165 deg, points near -x; the barrel, at -x, turns it the right way round (to the
    # cap), and O is 2 cm from the barrel's centroid (x = -2 cm) along it.
    assert found.pose_class == pen and np.degrees(found.yaw) == pytest.approx(345.0)
    axis = np.array([np.cos(found.yaw), np.sin(found.yaw)])
    np.testing.assert_allclose(found.p_WO[:2], np.array([-0.02, 0.0]) + 0.02 * axis, atol=1e-3)


def test_the_decision_rests_on_the_images_and_the_calibration_not_the_plants_table(monkeypatch):
    """Poisoned truth: the same frame decided twice, the second time with every reading of the plant's table
    answering 5 cm off: the classification, the grasp and place poses and the planning world are the same, and
    the planners check the measured table, the plant's left out."""
    from drake_grasp.scenarios.station import Station

    rig = pc.pose_class_rig("mixed", "ideal")
    station = rig.station
    context = station.diagram.CreateDefaultContext()
    X_WT = pc.table_top(station, context)
    pc.set_objects(station, context, {"pen": pc.object_pose(X_WT, "pen", False, 0.4, np.array([0.16, 0.03])),
                                      "box": pc.object_pose(X_WT, "box", False, 1.2, np.array([0.12, -0.1]))})
    rgb = station.render(pc.CAMERA, context, ("rgb",))["rgb"]
    destination = rig.X_WT_measured @ np.array([*pc.DESTINATION_T, 0.0])

    def decide(rig):
        seen = rig.classifier.estimate(rgb)
        transform = pc.PoseClassGraspTransform(rig.trial.planning, rig.X_WT_measured)
        return seen, transform.targets(_request(list(seen.objects), rig.station), pc.PoseClassTask("pen", destination))

    seen, targets = decide(rig)
    assert isinstance(targets, GraspTargets), targets
    assert "table" not in targets.world.known and abs(
        targets.world.boxes[0].p_WB[2] + targets.world.boxes[0].size[2] / 2 - rig.X_WT_measured.translation()[2]) < 1e-6
    poisoned = RigidTransform([0.0, 0.0, 0.05]) @ X_WT
    monkeypatch.setattr(Station, "fixture_top", lambda self, context, fixture: poisoned)
    monkeypatch.setattr(pc, "table_top", lambda station, context: poisoned)
    pc.pose_class_rig.cache_clear()
    seen_again, targets_again = decide(pc.pose_class_rig("mixed", "ideal"))
    assert [(o.object, o.pose_class) for o in seen.objects] == [(o.object, o.pose_class) for o in seen_again.objects]
    for o, again in zip(seen.objects, seen_again.objects):
        np.testing.assert_allclose(o.p_WO, again.p_WO, atol=1e-12)
    for a, b in zip(targets.objects[0], targets_again.objects[0]):
        np.testing.assert_allclose(a[pc.ARM].X_WG.GetAsMatrix4(), b[pc.ARM].X_WG.GetAsMatrix4(), atol=1e-12)
        for place, place_again in zip(a[pc.ARM].X_WG_places, b[pc.ARM].X_WG_places):
            np.testing.assert_allclose(place.GetAsMatrix4(), place_again.GetAsMatrix4(), atol=1e-12)
    np.testing.assert_allclose(targets.world.boxes[0].p_WB, targets_again.world.boxes[0].p_WB, atol=1e-12)
    pc.pose_class_rig.cache_clear()


def test_each_object_names_one_segment_the_likeliest_labelling_of_the_frame():
    """Three segments, largest first, over two objects' classes: the largest looks a little more like the box
    than the small one does, but the small one is nothing else, so the largest is the pen; a third segment
    that is likely only as an object already named stays unnamed, and so does one no object is likely for."""
    from types import SimpleNamespace

    from drake_grasp.perception.pose_classifier import label_segments

    classes = (SimpleNamespace(object="box"), SimpleNamespace(object="box"), SimpleNamespace(object="pen"))
    probabilities = np.array([[0.30, 0.25, 0.45],   # box 0.55 over pen 0.45
                              [0.50, 0.49, 0.01],   # box 0.99
                              [0.40, 0.29, 0.01]])  # box again, less: a part cut off the box
    assert label_segments(probabilities, classes) == [2, 0, None]
    assert label_segments(probabilities[:1], classes) == [0]  # alone, the box's likeliest class
    nothing = np.array([[0.005, 0.004, 0.991]]) @ np.diag([1.0, 1.0, 0.0])
    assert label_segments(nothing, classes) == [None]


def test_an_object_is_put_down_beside_a_destination_just_too_tight(station):
    """A pen lying 6 cm from the destination leaves no turn of the box on the destination itself 1 cm clear of
    it: the box is put down a centimetre or so away from the pen instead (success is within 3 cm); at 4.5 cm no
    spot within 1.5 cm will do."""
    X_WT = pc.table_top(station, station.diagram.CreateDefaultContext())
    transform = pc.PoseClassGraspTransform(planning_for(station), X_WT)
    destination = X_WT @ np.array([*pc.DESTINATION_T, 0.0])
    box = PoseClassDetection(True, 0.9, object="box", pose_class=0, yaw=0.0, p_WO=X_WT @ np.array([0.15, 0.1, 0.02]))
    task = pc.PoseClassTask("box", destination)
    gaps = []
    for gap in (0.06, 0.045):
        pen = PoseClassDetection(True, 0.8, object="pen", pose_class=0, yaw=np.pi / 2,
                                 p_WO=destination + X_WT.rotation() @ [gap, 0.0, 0.006])
        gaps.append(transform.targets(_request([box, pen], station), task))
    tight, taken = gaps
    assert isinstance(tight, GraspTargets) and 0.0 < tight.info["place_shift_m"] <= 0.015
    for alternative in tight.objects[0]:
        for X_WG_place in alternative[pc.ARM].X_WG_places:
            away = X_WT.inverse() @ X_WG_place.translation() - X_WT.inverse() @ destination
            assert away[0] < 0.0  # away from the pen, on its other side
    assert isinstance(taken, PlanFailure) and "within 1.5 cm" in taken.reason
