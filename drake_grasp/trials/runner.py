"""The trial runner: one trial's simulation on a rig, from the pipeline's presentation until the planner ends, and
what it leaves for the pipeline's scorer.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context

from drake_grasp.campaigns.campaign import Output
from drake_grasp.planning.planner import CLOSED_MODES, Mode, PlannerStatus
from drake_grasp.profiling import profile
from drake_grasp.trials.contacts import Contact
from drake_grasp.trials.holders import HandOver
from drake_grasp.trials.rig import TrialRig
from drake_grasp.visualization.meshcat import draw_triad

R = TypeVar("R")  # a pipeline's trial result: outcome, reason, frames and wall_time_s among its fields

MAX_SIM_TIME = 14.0  # s per trial
CHUNK = 0.05  # s between the trial runner's checks (release, contacts, end)


@dataclass
class TrialOutcome:
    """What a simulated trial leaves for its scorer: the planner's last status, the first forbidden contact
    (None: none), each hold's hand-over, and with ``keep_frames`` the annotated camera frames."""

    status: PlannerStatus
    contact: Contact | None
    frames: dict[str, np.ndarray]
    hand_overs: list[HandOver] = field(default_factory=list)
    sim_time_s: float = 0.0  # simulated seconds
    simulated_s: float = 0.0  # wall seconds the simulator ran (AdvanceTo)
    measured_s: dict[str, float] = field(default_factory=dict)  # of those, the station stopwatch's parts

    def unfinished(self) -> tuple[str, str] | None:
        """(outcome, reason) of a trial the planner did not finish: its failure, a ``collision`` where a robot
        link touched something before the time ran out, else a ``timeout``; None when it is done."""
        if self.status.mode == Mode.FAILED:
            return self.status.failure.outcome, self.status.failure.reason
        if self.status.mode != Mode.DONE:
            if self.contact is not None:
                return "collision", str(self.contact)
            return "timeout", f"planner still in {self.status.mode.value}"
        return None


def recorded_output(trial: int, object_name: str, record: dict, frames: dict[str, np.ndarray], meshcat: Meshcat
                    ) -> Output:
    """A demo trial's campaign output: its record, its Meshcat recording and its annotated frames."""
    files: dict[str, str | np.ndarray] = {
        "recording.html" if trial == 0 else f"recording_{trial}.html": meshcat.StaticHtml()}
    for name, image in frames.items():
        files[f"frames/trial{trial}_{object_name}_{name}.png"] = image
    return Output(record, files)


class TrialRun:
    """One trial's simulation on a rig: set the world up (the pipeline's presentation), then run until the
    planner ends."""

    def __init__(self, rig: TrialRig, seed: tuple[int, int] = (0, 0)):
        """``seed``: (campaign seed, trial index), for the realistic sensor models."""
        self.rig = rig
        self.simulator = Simulator(rig.diagram)
        self.root = self.simulator.get_mutable_context()
        self.context = rig.diagram.GetMutableSubsystemContext(rig.station.diagram, self.root)
        rig.station.set_sensing_seed(self.context, seed)

    def set_task(self, task: object) -> None:
        """What the grasp transform is to grasp this trial, and how."""
        rig = self.rig
        rig.grasp_transform.set_task(rig.diagram.GetMutableSubsystemContext(rig.grasp_transform, self.root), task)

    def set_targets(self, instances: Sequence[str]) -> None:
        """The model instances the fingers may touch this trial (the rig's ``targets`` otherwise)."""
        rig = self.rig
        rig.contact_monitor.set_targets(rig.diagram.GetMutableSubsystemContext(rig.contact_monitor, self.root),
                                        instances)

    def run(self, q_home: np.ndarray, looks: list[np.ndarray], keep_frames: bool = False,
            max_time: float = MAX_SIM_TIME) -> TrialOutcome:
        """Simulate until the planner is done or failed (at most ``max_time`` s), having looked from
        ``looks`` in turn while an object was not found: the holders hand their objects over
        (:meth:`_hand_over`); the contact monitor watches every step."""
        rig, station, context = self.rig, self.rig.station, self.context
        station.stopwatch.reset()
        simulated = 0.0
        station.initialize(context)
        planner_context = rig.diagram.GetMutableSubsystemContext(rig.planner, self.root)
        rig.planner.reset(planner_context, q_home, looks)
        self.simulator.Initialize()
        if station.visualizer is not None:
            station.visualizer.StartRecording()
        frames, drawn = {}, False
        hand_overs = [HandOver() for _ in station.holds]
        monitor_context = rig.diagram.GetSubsystemContext(rig.contact_monitor, self.root)
        while self.root.get_time() < max_time:
            started = time.perf_counter()
            self.simulator.AdvanceTo(self.root.get_time() + CHUNK)
            simulated += time.perf_counter() - started
            status = rig.planner.status(planner_context)
            if status.plan is not None and not drawn:
                # Planned: nothing reads the camera's frames any more, so it stops rendering them.
                station.diagram.GetInputPort(f"{rig.camera}.enabled").FixValue(context, [0.0])
                if station.meshcat is not None:
                    _draw_plan(station.meshcat, status, self.root.get_time())
                drawn = True
            if keep_frames and "perceived" not in frames and status.estimates:
                # The frame as the camera delivered it, drawn with the pose the robot believed it was taken from.
                image = station.diagram.GetOutputPort(f"{rig.camera}.rgb_image").Eval(context).data[:, :, :3].copy()
                camera = rig.believed_camera(self.root)
                for row, (annotate, estimate) in enumerate(zip(rig.annotators, status.estimates)):
                    image = annotate(image, estimate, camera, row=row)  # one caption row per object
                frames["perceived"] = image
            self._hand_over(status, hand_overs, monitor_context)
            if status.mode in (Mode.DONE, Mode.FAILED):
                break
        if station.visualizer is not None:
            station.visualizer.StopRecording()
            station.visualizer.PublishRecording()
        if keep_frames:
            frames["final"] = station.render(rig.camera, context)["rgb"]
        return TrialOutcome(status, rig.contact_monitor.first_contact(monitor_context), frames, hand_overs,
                            self.root.get_time(), simulated, dict(station.stopwatch.seconds))

    def _hand_over(self, status: PlannerStatus, hand_overs: list[HandOver], monitor_context: Context) -> None:
        """Play the holders: each lets go once a closed gripper holds its object (a person feels the pull); a
        holder that gives way at ``yields_at`` N lets go when the open gripper pushes the object harder."""
        station, monitor, t = self.rig.station, self.rig.contact_monitor, self.root.get_time()
        for index, (hold, hand_over) in enumerate(zip(station.scenario.holds, hand_overs)):
            if hand_over.released is not None:
                continue
            body = int(station.holds[index].object.body().index())
            push = monitor.push(monitor_context, body)
            if hold.yields_at is not None and push is not None and push[0] > hold.yields_at:
                hand_over.released, hand_over.pushed = t, push[0]
            elif (status.plan is not None and status.plan.release_hold and status.mode in CLOSED_MODES
                  and monitor.gripping(monitor_context, body)):
                hand_over.released = t
            if hand_over.released is not None:
                station.release(self.context, index)


def _draw_plan(meshcat: Meshcat, status: PlannerStatus, t: float) -> None:
    """Show (in the recording from time ``t``) each object frame vision estimated and each target gripper
    frame X_WG the plan grasps at."""
    plans = status.plan.info.get("plans", [status.plan])
    frames = [(f"/trial/estimated_object_{i}", e.X_WO, 0.06) for i, e in enumerate(status.estimates)
              if getattr(e, "X_WO", None) is not None]
    frames += [(f"/trial/target_gripper_{i}", p.info["X_WG"], 0.1) for i, p in enumerate(plans)]
    for path, X, length in frames:
        draw_triad(meshcat, path, length=length, radius=0.003, opacity=0.9)
        meshcat.SetProperty(path, "visible", False, 0.0)
        meshcat.SetTransform(path, X, t)
        meshcat.SetProperty(path, "visible", True, t)


def conclude(result: R, outcome: TrialOutcome, score: Callable[[], dict[str, Any]], *, started: float,
             keep_frames: bool) -> R:
    """The end of every pipeline's trial: where the planner did not finish, its failure (a collision, the time
    running out: :meth:`TrialOutcome.unfinished`); else the fields ``score`` gives (the pipeline's scoring of
    the final state: ``outcome``, ``reason`` and its own figures) set on ``result``; the frames kept with
    ``keep_frames``; the wall time since ``started`` (``time.perf_counter()``), the simulated time and where the
    wall time went (``profile_s``)."""
    if (failure := outcome.unfinished()) is not None:
        result.outcome, result.reason = failure
    else:
        for name, value in score().items():
            setattr(result, name, value)
    if keep_frames:
        result.frames = outcome.frames
    result.wall_time_s = time.perf_counter() - started
    result.sim_time_s = round(outcome.sim_time_s, 3)
    result.profile_s = profile(outcome.measured_s, outcome.simulated_s, result.wall_time_s)
    return result


@dataclass(kw_only=True)
class TrialFigures:
    """What every pipeline's trial result carries beside its own fields: the perception and planning times, the
    wall and simulated times, where the wall time went, and with ``keep_frames`` the annotated frames."""

    perception_s: float | None = None
    planning_s: float | None = None
    wall_time_s: float = 0.0
    sim_time_s: float | None = None
    profile_s: dict[str, float] | None = None  # where the wall time went (drake_grasp.profiling.PARTS)
    frames: dict[str, np.ndarray] = field(default_factory=dict)

    def record(self) -> dict[str, Any]:
        """The trial's record (``trials.jsonl``): each pipeline's result gives its own."""
        raise NotImplementedError


def timing_record(result: TrialFigures) -> dict[str, Any]:
    """A trial record's timing fields: ``wall_time_s``, ``sim_time_s`` and ``profile_s`` (where the wall time
    went, :data:`drake_grasp.profiling.PARTS`; None for a trial that did not simulate)."""
    return {"wall_time_s": round(result.wall_time_s, 3), "sim_time_s": result.sim_time_s,
            "profile_s": result.profile_s}
