"""The serial link to the 5-DOF arm's microcontroller: frames, the client against a simulated microcontroller
with injected faults, trajectory streaming, the Drake system and ``drake-grasp stream``."""

import json
import os
import re
import threading
import time
import tty

import numpy as np
import pytest
from cobs import cobs
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_grasp.cli.main import main
from drake_grasp.control.joint_trajectory import JointTrajectory, load_trajectory, save_trajectory
from drake_grasp.control.serial_link import (
    ANGLE_UNIT_RAD,
    DELIMITER,
    Frame,
    FrameError,
    FrameType,
    LinkError,
    SerialLink,
    SerialStreamer,
    ServoLimitError,
    ServoLimits,
    SimulatedMicrocontroller,
    arm5_servo_limits,
    crc16,
    decode_angles,
    decode_frame,
    encode_angles,
    encode_frame,
    stream_trajectory,
)
from drake_grasp.errors import UserError

LIMITS = arm5_servo_limits()
TIMEOUT = 0.03  # s: an ACK on a pty comes back in well under a millisecond
HALF_UNIT = ANGLE_UNIT_RAD / 2 + 1e-12


@pytest.fixture
def sim():
    with SimulatedMicrocontroller(LIMITS) as microcontroller:
        yield microcontroller


@pytest.fixture
def link(sim):
    with SerialLink(sim.port, LIMITS, ack_timeout=TIMEOUT, retries=2) as client:
        yield client


def _ramp(seconds: float = 0.5) -> JointTrajectory:
    return JointTrajectory(LIMITS.joints, np.array([0.0, seconds]),
                           np.array([[0.0, -0.3, 1.4, 1.2, 0.0], [0.5, 0.2, 1.0, -0.4, 1.5]]))


def test_servo_limits_come_from_the_arm5_model():
    assert LIMITS.joints == ("base_yaw_joint", "shoulder_joint", "elbow_joint", "wrist_pitch_joint",
                             "wrist_roll_joint")
    np.testing.assert_allclose(LIMITS.upper, np.pi / 2)
    np.testing.assert_allclose(LIMITS.lower, -np.pi / 2)


def test_crc_is_ccitt_false():
    assert crc16(b"123456789") == 0x29B1


@settings(max_examples=60, deadline=None)
@given(sequence=st.integers(0, 255), frame_type=st.sampled_from(list(FrameType)), payload=st.binary(max_size=40))
def test_frame_round_trip(sequence, frame_type, payload):
    frame = Frame(sequence, frame_type, payload)
    line = encode_frame(frame)
    assert line[:1] == DELIMITER and line[-1:] == DELIMITER and DELIMITER not in line[1:-1]
    assert decode_frame(line[1:-1]) == frame


def test_angles_round_trip_to_the_fixed_point_unit():
    angles = np.array([0.0, -1.5707963, 1.5707963, 0.123456, -0.00004])
    np.testing.assert_allclose(decode_angles(encode_angles(angles)), angles, atol=HALF_UNIT)


def test_frames_round_trip_through_a_port():
    with SerialLink("loop://", LIMITS, ack_timeout=TIMEOUT) as loop:
        frame = Frame(7, FrameType.ANGLES, encode_angles([0.1, 0.0, -0.2, 0.3, 0.0]))
        loop._port.write(encode_frame(frame))
        echoed = loop._port.read(len(encode_frame(frame)))
    assert decode_frame(echoed[1:-1]) == frame


def test_crc_rejects_every_flipped_bit():
    raw = bytes([3, FrameType.ANGLES]) + encode_angles([0.1, 0.2, 0.3, 0.4, 0.5])
    raw += crc16(raw).to_bytes(2, "little")
    for bit in range(len(raw) * 8):
        corrupted = bytearray(raw)
        corrupted[bit // 8] ^= 1 << (bit % 8)
        with pytest.raises(FrameError, match="bad CRC"):
            decode_frame(cobs.encode(bytes(corrupted)))


def test_the_microcontroller_receives_exactly_the_streamed_angles(sim, link):
    trajectory = _ramp()
    report = stream_trajectory(link, trajectory, rate_hz=40.0, realtime=False)
    _, sent = trajectory.reordered(LIMITS.joints).sample(40.0)
    assert report.failure is None and report.samples == report.frames_acked == len(sent) == 21
    assert report.attempts == 21
    np.testing.assert_allclose(sim.received, sent, atol=HALF_UNIT)


def test_stream_reorders_the_joints_and_keeps_real_time(sim, link):
    trajectory = _ramp(0.2)
    shuffled = JointTrajectory(trajectory.joints[::-1], trajectory.times, trajectory.positions[:, ::-1])
    start = time.monotonic()
    report = stream_trajectory(link, shuffled, rate_hz=20.0)
    assert time.monotonic() - start >= 0.2 - 1e-3
    np.testing.assert_allclose(sim.received, trajectory.sample(20.0)[1], atol=HALF_UNIT)
    assert report.max_lateness_s < 0.05


def test_a_dropped_ack_is_retried_and_applied_once(sim, link):
    link.send([0.1] * 5)
    sim.drop_replies = 2
    link.send([0.2] * 5)
    assert link.frames_acked == 2 and link.attempts == 4
    np.testing.assert_allclose(sim.received, [[0.1] * 5, [0.2] * 5], atol=HALF_UNIT)  # the resends not applied


def test_a_held_posture_is_applied_each_time(sim, link):
    for _ in range(3):
        link.send([0.3] * 5)
    assert len(sim.received) == 3


def test_each_frame_is_one_write(sim, link, monkeypatch):
    writes = []
    write = link._port.write
    monkeypatch.setattr(link._port, "write", lambda data: writes.append(bytes(data)) or write(data))
    sim.drop_replies = 1
    link.send([0.1] * 5)
    frame = encode_frame(Frame(0, FrameType.ANGLES, encode_angles([0.1] * 5)))
    assert writes == [frame, frame]  # the first attempt and its resend, each whole


def test_a_cut_off_frame_is_never_applied(sim, link):
    cut = encode_frame(Frame(0, FrameType.ANGLES, encode_angles([0.5] * 5)))[:-6]
    link._port.write(cut)  # a write cut short: its frame end never comes
    link.send([0.2] * 5)  # the leading delimiter closes the cut frame, which fails its CRC
    np.testing.assert_allclose(sim.received, [[0.2] * 5], atol=HALF_UNIT)
    assert sim.corrupt_frames == 1


def test_a_late_ack_of_the_previous_frame_is_skipped():
    master, slave = os.openpty()
    tty.setraw(slave)

    def device() -> None:  # answers frame 1 with a late ACK of frame 0 before its own
        for sequence in (0, 1):
            os.read(master, 64)
            late = encode_frame(Frame(0, FrameType.ACK)) if sequence else b""
            os.write(master, late + encode_frame(Frame(sequence, FrameType.ACK)))

    thread = threading.Thread(target=device, daemon=True)
    thread.start()
    with SerialLink(os.ttyname(slave), LIMITS, ack_timeout=0.5, retries=0) as link:
        link.send([0.0] * 5)
        link.send([0.1] * 5)
        assert link.attempts == 2
    thread.join()
    os.close(master)
    os.close(slave)


def test_a_stall_is_reported_after_the_retries(sim, link):
    sim.stall = True
    start = time.monotonic()
    with pytest.raises(LinkError, match="not acknowledged after 3 attempts: no answer") as e:
        link.send([0.1] * 5)
    assert e.value.kind == "stalled"
    assert time.monotonic() - start >= 3 * TIMEOUT
    assert len(sim.received) == 0
    sim.stall = False
    link.send([0.2] * 5)  # the link recovers with the next frame
    np.testing.assert_allclose(sim.received, [[0.2] * 5], atol=HALF_UNIT)


@pytest.mark.parametrize("fault, reason", [("bad_crc_replies", "bad CRC"),
                                            ("wrong_sequence_replies", "ACK of frame 1 while awaiting")])
def test_garbage_answers_are_reported(sim, link, fault, reason):
    setattr(sim, fault, 100)
    with pytest.raises(LinkError, match=reason) as e:
        link.send([0.1] * 5)
    assert e.value.kind == "garbage"


def test_one_garbage_answer_is_retried(sim, link):
    sim.bad_crc_replies = 1
    link.send([0.1] * 5)
    assert link.attempts == 2 and len(sim.received) == 1


def test_an_echoing_port_is_garbage():
    with SerialLink("loop://", LIMITS, ack_timeout=TIMEOUT, retries=1) as loop:
        with pytest.raises(LinkError, match="ANGLES of frame 0") as e:
            loop.send([0.0] * 5)
    assert e.value.kind == "garbage"


def test_a_nak_is_refused():
    narrow = ServoLimits(LIMITS.joints, LIMITS.lower / 2, LIMITS.upper / 2)
    with SimulatedMicrocontroller(narrow) as sim, SerialLink(sim.port, LIMITS, ack_timeout=TIMEOUT,
                                                             retries=1) as link:
        with pytest.raises(LinkError, match="NAK .OUT_OF_LIMITS") as e:
            link.send([1.2, 0, 0, 0, 0])
        assert e.value.kind == "refused"


def test_a_dropped_link_stops_the_stream_with_a_report(sim, link):
    sim.hang_up_after = 3
    report = stream_trajectory(link, _ramp(), rate_hz=20.0, realtime=False)
    assert report.failure is not None and report.failure.kind == "dropped"
    assert report.frames_acked == 3 and report.to_json()["failure"]["sample"] == 3
    assert len(sim.received) == 3


def test_a_port_that_cannot_open():
    with pytest.raises(LinkError, match="/dev/no-such-port: cannot open") as e:
        SerialLink("/dev/no-such-port", LIMITS)
    assert e.value.kind == "open"


def _one_frame_bytes() -> int:
    return len(encode_frame(Frame(0, FrameType.ANGLES, encode_angles([0.0] * 5))))


@pytest.mark.parametrize("bad", [[0.0, 1.6, 0.0, 0.0, 0.0], [-1.58, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, np.nan, 0.0, 0.0]])
def test_an_out_of_limit_angle_is_refused_before_a_byte_is_written(sim, link, bad):
    with pytest.raises(ServoLimitError, match="outside the servo limits"):
        link.send(bad)
    link.send([0.0] * 5)  # acknowledged: the microcontroller has read everything written before it
    assert sim.bytes_received == _one_frame_bytes() and len(sim.received) == 1
    assert link.attempts == 1


def test_a_trajectory_out_of_limits_sends_nothing(sim, link):
    trajectory = JointTrajectory(LIMITS.joints, np.array([0.0, 1.0, 2.0]),
                                 np.array([[0.0] * 5, [0.1] * 5, [0.0, 0.0, 0.0, 1.7, 0.0]]))
    with pytest.raises(ServoLimitError, match="sample 39: wrist_pitch_joint = 1.62 rad"):
        stream_trajectory(link, trajectory, rate_hz=20.0, realtime=False)
    link.send([0.0] * 5)
    assert sim.bytes_received == _one_frame_bytes()


def _streamer_diagram(link: SerialLink, q: PiecewisePolynomial, period_s: float = 0.05):
    builder = DiagramBuilder()
    source = builder.AddSystem(TrajectorySource(q))
    streamer = builder.AddSystem(SerialStreamer(link, period_s))
    builder.Connect(source.get_output_port(), streamer.get_input_port())
    return Simulator(builder.Build()), streamer


def test_the_streamer_sends_the_commanded_angles_periodically(sim, link):
    start, end = np.array([0.0, -0.3, 1.4, 1.2, 0.0]), np.array([0.5, 0.2, 1.0, -0.4, 1.5])
    q = PiecewisePolynomial.FirstOrderHold([0.0, 0.2], np.column_stack([start, end]))
    simulator, streamer = _streamer_diagram(link, q)
    simulator.AdvanceTo(0.21)
    times = np.arange(5) * 0.05
    np.testing.assert_allclose(sim.received, [q.value(t).ravel() for t in times], atol=HALF_UNIT)
    assert streamer.failures == []


def test_the_streamer_records_failures_and_goes_on(sim, link):
    q = PiecewisePolynomial.FirstOrderHold([0.0, 0.3], np.array([[0.0, 0.0], [0.0, 3.0], [0, 0], [0, 0], [0, 0]]))
    simulator, streamer = _streamer_diagram(link, q, period_s=0.1)
    sim.hang_up_after = 1
    simulator.AdvanceTo(0.25)  # the shoulder at 0, 1 and 2 rad at t = 0, 0.1, 0.2: sent, dropped, refused
    assert [(f.time, f.kind) for f in streamer.failures] == [(pytest.approx(0.1), "dropped"),
                                                             (pytest.approx(0.2), "limits")]
    assert len(sim.received) == 1


def test_a_trajectory_file_round_trip(tmp_path):
    q = PiecewisePolynomial.FirstOrderHold([0.0, 0.25], np.array([[0.0, 0.5]] * 5))
    trajectory = JointTrajectory.from_drake(q, LIMITS.joints, rate_hz=10.0)
    np.testing.assert_allclose(trajectory.times, [0.0, 0.1, 0.2, 0.25])  # the end included
    path = save_trajectory(tmp_path / "plan.json", trajectory)
    assert set(json.loads(path.read_text())) == {"joints", "times", "positions"}
    loaded = load_trajectory(path)
    assert loaded.joints == trajectory.joints
    np.testing.assert_array_equal(loaded.positions, trajectory.positions)


GOOD = {"joints": list(LIMITS.joints), "times": [0.0, 0.1], "positions": [[0.0] * 5, [0.1] * 5]}


@pytest.mark.parametrize("text, message", [
    ("{not json", "not valid JSON"),
    ("[1, 2]", "expected a JSON object"),
    (json.dumps({"joints": GOOD["joints"], "times": [0.0]}), "missing field 'positions'"),
    (json.dumps(GOOD | {"times": [0.0, 0.0]}), r"times\[1\] = 0.0 does not follow"),
    (json.dumps(GOOD | {"times": [0.0, "a"]}), r"times\[1\] = 'a' is not a finite number"),
    (json.dumps(GOOD | {"positions": [[0.0] * 5]}), "positions: expected 2 rows"),
    (json.dumps(GOOD | {"positions": [[0.0] * 5, [0.0] * 4]}), r"positions\[1\]: expected 5 angles"),
    (json.dumps(GOOD | {"positions": [[0.0] * 5, [0.0, None, 0, 0, 0]]}), r"positions\[1\]\[1\] = None"),
    (json.dumps(GOOD | {"joints": ["a", "a", "b", "c", "d"]}), "a name appears twice"),
])
def test_a_bad_trajectory_file_names_the_field(tmp_path, text, message):
    path = tmp_path / "plan.json"
    path.write_text(text)
    with pytest.raises(UserError, match=message) as e:
        load_trajectory(path)
    assert str(e.value).startswith(str(path))


def _write(tmp_path, data) -> str:
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(data))
    return str(path)


def test_stream_command_with_a_simulated_microcontroller(tmp_path, capsys):
    data = {"joints": list(LIMITS.joints[::-1]), "times": [0.0, 0.2],
            "positions": [[0.0, 0.1, 0.2, 0.3, 0.4], [0.4, 0.3, 0.2, 0.1, 0.0]]}
    out = tmp_path / "out"
    assert main(["stream", "--trajectory", _write(tmp_path, data), "--simulate", "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["command"] == "stream" and report["port"] == "simulated" and report["baud"] == 9600
    assert report["samples"] == report["frames_acked"] == report["received_frames"] == 5
    assert report["failure"] is None and report["received_max_error_rad"] <= HALF_UNIT
    assert "every sample acknowledged" in (out / "report.md").read_text()


@pytest.mark.parametrize("data, message", [
    (GOOD | {"positions": [[0.0] * 5, [0.0, 0.0, 2.0, 0.0, 0.0]]},
     r"plan.json: positions\[1\]\[2\] = 2 rad \(elbow_joint\) is outside the servo limits"),
    (GOOD | {"joints": ["base_yaw_joint", "shoulder_joint", "elbow_joint", "wrist_pitch_joint", "gripper"]},
     r"plan.json: joints: missing \['wrist_roll_joint'\]; unknown \['gripper'\]"),
    ({"times": [0.0]}, "plan.json: missing field 'joints'"),
])
def test_stream_command_rejects_a_bad_trajectory_in_one_line(tmp_path, capsys, data, message):
    assert main(["stream", "--trajectory", _write(tmp_path, data), "--simulate", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert re.search(message, err), err


def test_stream_command_on_a_port_that_cannot_open(tmp_path, capsys):
    assert main(["stream", "--trajectory", _write(tmp_path, GOOD), "--port", "/dev/no-such-port"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --port /dev/no-such-port: cannot open") and err.count("\n") == 1


def test_stream_command_reports_a_stalled_port(tmp_path, capsys):
    out = tmp_path / "out"
    with SimulatedMicrocontroller(LIMITS, stall=True) as sim:
        code = main(["stream", "--trajectory", _write(tmp_path, GOOD), "--port", sim.port, "--ack-timeout", "0.03",
                     "--retries", "1", "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --port {sim.port}: frame 0 not acknowledged after 2 attempts") and \
        err.count("\n") == 1, err
    report = json.loads((out / "report.json").read_text())
    assert report["failure"]["kind"] == "stalled" and report["frames_acked"] == 0


def test_stream_command_rejects_a_rate_the_baud_cannot_carry(tmp_path, capsys):
    assert main(["stream", "--trajectory", _write(tmp_path, GOOD), "--simulate", "--rate", "100"]) == 2
    assert "--rate 100 Hz is more than 9600 baud carries" in capsys.readouterr().err
