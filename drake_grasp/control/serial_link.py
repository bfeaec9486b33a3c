"""The serial link to the low-cost 5-DOF arm's microcontroller: joint angles streamed along a trajectory.

The grasp-rectangle paper sends the planned joint angles with pyserial at 9600 baud to an Arduino Nano that
drives the servos. This module gives that link a protocol a microcontroller can check, a client, a simulated
microcontroller on a pty pair, a trajectory streamer and a Drake system.

Protocol
--------
Every frame, in both directions, is ``0x00 COBS(body + crc) 0x00`` where

* ``body = sequence (u8) | type (u8) | payload``, ``crc`` = CRC-16/CCITT-FALSE (polynomial 0x1021, initial
  value 0xFFFF) of ``body``, little-endian;
* COBS (consistent overhead byte stuffing) removes every 0x00 from the frame, so 0x00 only delimits frames.
  The leading delimiter closes whatever a cut-off write left on the line: a partial frame then fails its
  CRC and is discarded, so the microcontroller never applies half a frame.

Frame types:

* ``ANGLES`` (0x41, host -> microcontroller): ``payload = count (u8) | count x int16`` little-endian, the
  joint angles in the servo order (:func:`arm5_servo_limits`) as fixed-point integers of
  :data:`ANGLE_UNIT_RAD` (0.1 mrad, so +-3.2767 rad at most).
* ``ACK`` (0x06): the microcontroller applied (or already had) the frame of that ``sequence``; no payload.
* ``NAK`` (0x15): it refused the frame of that ``sequence``; ``payload = reason (u8)``, a :class:`NakReason`.

The host numbers its ANGLES frames 0, 1, ..., 255, 0, ... and waits up to ``ack_timeout`` for the ACK of
that number. No ACK (a timeout), a NAK, a frame that fails COBS or CRC, or an ACK of another number is a
failed attempt: the host sends the same frame again, up to ``retries`` times, then reports a
:class:`LinkError` of kind ``"stalled"``, ``"refused"`` or ``"garbage"`` (the last attempt's failure). A
port that cannot be read or written any more is ``"dropped"`` at once. A late ACK of the previous number
is skipped. The microcontroller acknowledges a repeated frame (same number, same angles) without applying
it twice, and silently drops a frame that fails COBS or CRC (the host's timeout resends it). Angles outside
the servo limits are refused by the host before a byte is written (:class:`ServoLimitError`).

At 9600 baud a 5-angle frame and its ACK take about 26 ms on the line (:func:`round_trip_s`), so the
link carries up to about 38 frames a second. An Arduino that resets when its port opens needs a second or
two before it answers (``drake-grasp stream --settle``).
"""

from __future__ import annotations

import binascii
import os
import select
import struct
import termios
import threading
import time
import tty
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Literal

import numpy as np
import serial
from cobs import cobs
from pydrake.systems.framework import Context, LeafSystem

from drake_grasp.control.joint_trajectory import JointTrajectory

DELIMITER = b"\x00"
ANGLE_UNIT_RAD = 1e-4
MAX_FRAME_BYTES = 600  # a COBS segment longer than this is line noise, not a frame
BITS_PER_BYTE = 10  # 8N1: start bit, 8 data bits, stop bit
_INT16_MAX = 32767
_PORT_ERRORS = (serial.SerialException, OSError, termios.error)

LinkErrorKind = Literal["open", "dropped", "stalled", "refused", "garbage"]


class FrameType(IntEnum):
    ANGLES = 0x41
    ACK = 0x06
    NAK = 0x15


class NakReason(IntEnum):
    """Why the microcontroller refused a well-formed frame."""

    BAD_PAYLOAD = 1  # not ``count | count x int16``, or another count than its servos
    UNKNOWN_TYPE = 2
    OUT_OF_LIMITS = 3


class FrameError(ValueError):
    """Bytes between two delimiters that are not a frame (bad COBS, too short, bad CRC, bad payload)."""


class LinkError(Exception):
    """The link failed: ``kind`` says how (``open``, ``dropped``, ``stalled``, ``refused``, ``garbage``)."""

    def __init__(self, kind: LinkErrorKind, message: str) -> None:
        super().__init__(message)
        self.kind = kind


class ServoLimitError(ValueError):
    """An angle outside its servo's limits (or not a number), found before anything was sent."""

    def __init__(self, joint: str, value: float, lower: float, upper: float, sample: int | None = None) -> None:
        where = f"sample {sample}: " if sample is not None else ""
        super().__init__(f"{where}{joint} = {value:.6g} rad is outside the servo limits [{lower:.6g}, {upper:.6g}]")
        self.joint, self.value, self.lower, self.upper, self.sample = joint, value, lower, upper, sample


@dataclass(frozen=True)
class Frame:
    sequence: int
    type: int  # a FrameType value (unknown values are kept, to be refused)
    payload: bytes = b""


# ----------------------------------------------------------------------------------------------
# Frames
# ----------------------------------------------------------------------------------------------
def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (polynomial 0x1021, initial value 0xFFFF): ``crc16(b"123456789") == 0x29B1``."""
    return binascii.crc_hqx(data, 0xFFFF)


def _delimited(raw: bytes) -> bytes:
    return DELIMITER + cobs.encode(raw) + DELIMITER


def encode_frame(frame: Frame) -> bytes:
    """The frame as it goes on the line: ``0x00 COBS(sequence | type | payload | crc) 0x00``."""
    body = bytes([frame.sequence, frame.type]) + frame.payload
    return _delimited(body + struct.pack("<H", crc16(body)))


def decode_frame(segment: bytes) -> Frame:
    """The frame of the COBS bytes between two delimiters; :class:`FrameError` when they are not one."""
    try:
        raw = cobs.decode(segment)
    except cobs.DecodeError as e:
        raise FrameError(f"not COBS ({e})") from None
    if len(raw) < 4:
        raise FrameError(f"{len(raw)} bytes, too short for a frame")
    body, (crc,) = raw[:-2], struct.unpack("<H", raw[-2:])
    if crc16(body) != crc:
        raise FrameError(f"bad CRC (0x{crc:04x}, computed 0x{crc16(body):04x})")
    return Frame(body[0], body[1], bytes(body[2:]))


def encode_angles(angles: Sequence[float]) -> bytes:
    """``count | count x int16``: the angles in units of :data:`ANGLE_UNIT_RAD`, rounded."""
    counts = np.round(np.asarray(angles, dtype=float) / ANGLE_UNIT_RAD)
    if len(counts) > 255 or np.any(np.abs(counts) > _INT16_MAX):
        raise ValueError(f"{len(counts)} angles up to {np.max(np.abs(counts)) * ANGLE_UNIT_RAD:.4g} rad "
                         "do not fit a frame")
    return struct.pack(f"<B{len(counts)}h", len(counts), *counts.astype(int))


def decode_angles(payload: bytes) -> np.ndarray:
    """The angles (rad) of an ``ANGLES`` payload; :class:`FrameError` when it is not ``count | count x int16``."""
    if not payload or len(payload) != 1 + 2 * payload[0]:
        raise FrameError(f"an angles payload of {len(payload)} bytes")
    return np.array(struct.unpack(f"<{payload[0]}h", payload[1:]), dtype=float) * ANGLE_UNIT_RAD


def round_trip_s(joint_count: int, baud: int) -> float:
    """Line time of one ``ANGLES`` frame of ``joint_count`` angles and its ``ACK`` at ``baud`` (8N1)."""
    angles = encode_frame(Frame(0, FrameType.ANGLES, encode_angles(np.zeros(joint_count))))
    ack = encode_frame(Frame(0, FrameType.ACK))
    return (len(angles) + len(ack)) * BITS_PER_BYTE / baud


# ----------------------------------------------------------------------------------------------
# Servo limits
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ServoLimits:
    """The servos in frame order: each joint's ``[lower, upper]`` (rad)."""

    joints: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray

    def check(self, angles: Sequence[float], sample: int | None = None) -> np.ndarray:
        """``angles`` as an array when each lies within its servo's limits, else :class:`ServoLimitError`."""
        q = np.asarray(angles, dtype=float).ravel()
        if len(q) != len(self.joints):
            raise ValueError(f"{len(q)} angles for the {len(self.joints)} servos {list(self.joints)}")
        for joint, value, lower, upper in zip(self.joints, q, self.lower, self.upper):
            if not lower <= value <= upper:  # NaN fails too
                raise ServoLimitError(joint, float(value), float(lower), float(upper), sample)
        return q


def arm5_servo_limits() -> ServoLimits:
    """The 5-DOF arm's servos: the revolute joints of its model (:func:`drake_grasp.assets.robots.arm5`), in
    chain order (base yaw, shoulder, elbow, wrist pitch, wrist roll), with the model's joint limits."""
    from drake_grasp.assets.robots import arm5

    joints = [j for j in arm5().joints if j.type == "revolute"]
    return ServoLimits(tuple(j.name for j in joints), np.array([j.lower for j in joints], dtype=float),
                       np.array([j.upper for j in joints], dtype=float))


# ----------------------------------------------------------------------------------------------
# The host's side
# ----------------------------------------------------------------------------------------------
class SerialLink:
    """The host's end of the link: sends joint angles as ``ANGLES`` frames and waits for their ``ACK``.

    ``url`` is anything pyserial's ``serial_for_url`` opens: ``/dev/ttyUSB0``, ``/dev/pts/3`` (a
    :class:`SimulatedMicrocontroller`), ``loop://`` (which echoes the frames back: answers garbage).
    """

    def __init__(self, url: str, limits: ServoLimits, *, baud: int = 9600, ack_timeout: float = 0.1,
                 retries: int = 3) -> None:
        if baud <= 0 or ack_timeout <= 0 or retries < 0:
            raise ValueError(f"baud {baud}, ack_timeout {ack_timeout}, retries {retries}: positive, positive, >= 0")
        self.url, self.limits, self.baud, self.ack_timeout, self.retries = url, limits, baud, ack_timeout, retries
        try:
            self._port = serial.serial_for_url(url, baudrate=baud, timeout=ack_timeout, write_timeout=ack_timeout)
        except (serial.SerialException, ValueError, OSError) as e:
            raise LinkError("open", f"{url}: cannot open the port ({e})") from None
        self._sequence = 0  # the next frame's
        self.frames_acked = 0
        self.attempts = 0  # frames written, retries included

    def __enter__(self) -> SerialLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        try:
            self._port.close()
        except _PORT_ERRORS:
            pass  # a port that dropped has nothing left to close

    def send(self, angles: Sequence[float]) -> None:
        """Send one set of joint angles and return once the microcontroller acknowledged them.

        :class:`ServoLimitError` (nothing written) for an angle outside its servo's limits; :class:`LinkError`
        when the link dropped or no attempt was acknowledged."""
        payload = encode_angles(self.limits.check(angles))
        sequence, self._sequence = self._sequence, (self._sequence + 1) % 256
        frame = encode_frame(Frame(sequence, FrameType.ANGLES, payload))
        failures: list[tuple[LinkErrorKind, str]] = []
        for _ in range(self.retries + 1):
            self.attempts += 1
            failure = self._attempt(frame, sequence)
            if failure is None:
                self.frames_acked += 1
                return
            failures.append(failure)
        reasons = Counter(reason for _, reason in failures)  # in order of first appearance
        raise LinkError(failures[-1][0], f"{self.url}: frame {sequence} not acknowledged after {len(failures)} "
                        f"attempts: {'; '.join(r if n == 1 else f'{r} (x{n})' for r, n in reasons.items())}")

    def _attempt(self, frame: bytes, sequence: int) -> tuple[LinkErrorKind, str] | None:
        """Write the frame (one write of the whole frame) and wait for its ACK: None, or how it failed."""
        try:
            self._port.reset_input_buffer()  # stale replies belong to earlier frames
            self._port.write(frame)
        except serial.SerialTimeoutException:
            return "stalled", f"writing timed out after {self.ack_timeout:g} s"
        except _PORT_ERRORS as e:
            raise LinkError("dropped", f"{self.url}: the link dropped while writing ({e})") from None
        return self._await_ack(sequence)

    def _await_ack(self, sequence: int) -> tuple[LinkErrorKind, str] | None:
        deadline = time.monotonic() + self.ack_timeout
        pending = bytearray()
        while (remaining := deadline - time.monotonic()) > 0:
            try:
                self._port.timeout = remaining
                pending += self._port.read(max(1, self._port.in_waiting))
            except _PORT_ERRORS as e:
                raise LinkError("dropped", f"{self.url}: the link dropped while reading ({e})") from None
            while DELIMITER in pending:
                segment, _, rest = bytes(pending).partition(DELIMITER)
                pending = bytearray(rest)
                if not segment:
                    continue
                try:
                    reply = decode_frame(segment)
                except FrameError as e:
                    return "garbage", f"an answer that is not a frame: {e}"
                if reply.type == FrameType.ACK and reply.sequence == sequence:
                    return None
                if reply.type == FrameType.ACK and reply.sequence == (sequence - 1) % 256:
                    continue  # a late duplicate ACK of the previous frame
                if reply.type == FrameType.NAK and reply.sequence == sequence:
                    return "refused", f"NAK ({_nak_reason(reply.payload)})"
                name = FrameType(reply.type).name if reply.type in set(FrameType) else f"type 0x{reply.type:02x}"
                return "garbage", f"{name} of frame {reply.sequence} while awaiting the ACK of frame {sequence}"
            if len(pending) > MAX_FRAME_BYTES:
                return "garbage", f"{len(pending)} bytes without a frame delimiter"
        if pending:
            return "garbage", f"{len(pending)} bytes that end no frame within {self.ack_timeout:g} s"
        return "stalled", f"no answer within {self.ack_timeout:g} s"


def _nak_reason(payload: bytes) -> str:
    try:
        return NakReason(payload[0]).name
    except (IndexError, ValueError):
        return f"reason {payload.hex() or 'missing'}"


# ----------------------------------------------------------------------------------------------
# The microcontroller's side, simulated
# ----------------------------------------------------------------------------------------------
class SimulatedMicrocontroller:
    """The arm's microcontroller on a pty pair, in a thread: decodes frames, checks CRC and servo limits,
    acknowledges, keeps the angles it applied (:attr:`received`). Open a :class:`SerialLink` on :attr:`port`.

    Faults to inject (attributes, settable while it runs): ``drop_replies`` (the next N ACK/NAK are not sent),
    ``bad_crc_replies`` / ``wrong_sequence_replies`` (the next N replies carry a wrong CRC / another sequence
    number), ``stall`` (frames are read, neither applied nor answered), ``hang_up_after`` (the pty closes when
    a frame comes after that many were applied: the link drops); :meth:`hang_up` closes it at once.
    """

    def __init__(self, limits: ServoLimits, *, drop_replies: int = 0, bad_crc_replies: int = 0,
                 wrong_sequence_replies: int = 0, stall: bool = False, hang_up_after: int | None = None) -> None:
        self.limits = limits
        self.drop_replies, self.bad_crc_replies, self.wrong_sequence_replies = (drop_replies, bad_crc_replies,
                                                                                wrong_sequence_replies)
        self.stall, self.hang_up_after = stall, hang_up_after
        self.bytes_received = 0
        self.corrupt_frames = 0  # dropped for bad COBS or CRC
        self._received: list[np.ndarray] = []
        self._last: Frame | None = None  # the last frame applied
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._master, slave = os.openpty()
        self._slave: int | None = slave
        tty.setraw(slave)  # no echo, no line editing: bytes pass as they are
        self.port = os.ttyname(slave)
        self._thread = threading.Thread(target=self._run, name=f"SimulatedMicrocontroller {self.port}", daemon=True)
        self._thread.start()

    def __enter__(self) -> SimulatedMicrocontroller:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def received(self) -> np.ndarray:
        """The angle sets applied, in order: (frames, servos), rad (to :data:`ANGLE_UNIT_RAD`)."""
        with self._lock:
            return np.array(self._received).reshape(len(self._received), len(self.limits.joints))

    def hang_up(self) -> None:
        """Close the microcontroller's end of the pty: the host's next read or write fails (the link drops)."""
        self._stop.set()
        self._thread.join()

    def close(self) -> None:
        self.hang_up()
        if self._slave is not None:
            os.close(self._slave)
            self._slave = None

    def _run(self) -> None:
        buffer = bytearray()
        try:
            while not self._stop.is_set():
                if not select.select([self._master], [], [], 0.01)[0]:
                    continue
                chunk = os.read(self._master, 4096)
                self.bytes_received += len(chunk)
                buffer += chunk
                while DELIMITER in buffer and not self._stop.is_set():
                    segment, _, rest = bytes(buffer).partition(DELIMITER)
                    buffer = bytearray(rest)
                    if segment:
                        self._handle(segment)
                if len(buffer) > MAX_FRAME_BYTES:
                    buffer.clear()  # line noise: wait for the next delimiter
        finally:
            os.close(self._master)

    def _handle(self, segment: bytes) -> None:
        with self._lock:
            if self.hang_up_after is not None and len(self._received) >= self.hang_up_after:
                self._stop.set()  # the host has read the last ACK: it sent this frame after it
                return
            if self.stall:
                return
            try:
                frame = decode_frame(segment)
            except FrameError:
                self.corrupt_frames += 1
                return
            if frame.type != FrameType.ANGLES:
                return self._reply(frame.sequence, FrameType.NAK, bytes([NakReason.UNKNOWN_TYPE]))
            try:
                angles = decode_angles(frame.payload)
            except FrameError:
                return self._reply(frame.sequence, FrameType.NAK, bytes([NakReason.BAD_PAYLOAD]))
            if len(angles) != len(self.limits.joints):
                return self._reply(frame.sequence, FrameType.NAK, bytes([NakReason.BAD_PAYLOAD]))
            # The limits in the integers the frame carries: an angle at a limit rounds as the limit does.
            counts = np.round(angles / ANGLE_UNIT_RAD)
            if np.any(counts < np.round(self.limits.lower / ANGLE_UNIT_RAD)) or np.any(
                    counts > np.round(self.limits.upper / ANGLE_UNIT_RAD)):
                return self._reply(frame.sequence, FrameType.NAK, bytes([NakReason.OUT_OF_LIMITS]))
            if frame != self._last:  # not a resend of the frame applied last
                self._received.append(angles)
                self._last = frame
            self._reply(frame.sequence, FrameType.ACK)

    def _reply(self, sequence: int, frame_type: FrameType, payload: bytes = b"") -> None:
        if self.drop_replies > 0:
            self.drop_replies -= 1
            return
        if self.wrong_sequence_replies > 0:
            self.wrong_sequence_replies -= 1
            sequence = (sequence + 1) % 256
        data = encode_frame(Frame(sequence, frame_type, payload))
        if self.bad_crc_replies > 0:
            self.bad_crc_replies -= 1
            body = bytes([sequence, frame_type]) + payload
            data = _delimited(body + struct.pack("<H", crc16(body) ^ 0xA5A5))
        os.write(self._master, data)


# ----------------------------------------------------------------------------------------------
# Streaming
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StreamReport:
    """What :func:`stream_trajectory` did: samples planned, acknowledged, writes (retries included), the
    largest delay of a send behind its time, and the failure that stopped it (None: it streamed them all)."""

    samples: int
    frames_acked: int
    attempts: int
    wall_s: float
    max_lateness_s: float
    failure: LinkError | None = None

    def to_json(self) -> dict:
        failure = None if self.failure is None else {"kind": self.failure.kind, "message": str(self.failure),
                                                     "sample": self.frames_acked}
        return {"samples": self.samples, "frames_acked": self.frames_acked, "attempts": self.attempts,
                "retries": self.attempts - self.frames_acked - (failure is not None),
                "wall_s": round(self.wall_s, 4), "max_lateness_ms": round(self.max_lateness_s * 1000, 3),
                "failure": failure}


def stream_trajectory(link: SerialLink, trajectory: JointTrajectory, rate_hz: float = 20.0, *,
                      realtime: bool = True) -> StreamReport:
    """Send ``trajectory`` sampled at ``rate_hz`` (its joints in any order) over ``link``, each sample at its
    time from the start (``realtime``) or back to back.

    Every sample is checked against the servo limits before the first is sent (a :class:`ServoLimitError`
    names the sample). The first :class:`LinkError` stops the stream; it is returned in the report."""
    times, positions = trajectory.reordered(link.limits.joints).sample(rate_hz)
    for k, q in enumerate(positions):
        link.limits.check(q, sample=k)
    acked, attempts = link.frames_acked, link.attempts
    start = time.monotonic()
    max_lateness = 0.0
    failure = None
    for t, q in zip(times - times[0], positions):
        if realtime:
            lateness = time.monotonic() - (start + t)
            if lateness < 0:
                time.sleep(-lateness)
            max_lateness = max(max_lateness, lateness)
        try:
            link.send(q)
        except LinkError as e:
            failure = e
            break
    return StreamReport(len(times), link.frames_acked - acked, link.attempts - attempts, time.monotonic() - start,
                        max_lateness, failure)


@dataclass(frozen=True)
class SendFailure:
    """One periodic send of :class:`SerialStreamer` that failed: when (simulation time), how, why."""

    time: float
    kind: str  # a LinkError kind, or "limits" (refused before sending)
    message: str


class SerialStreamer(LeafSystem):
    """Streams the commanded joint angles (vector input ``q_commanded``, in servo order) to a
    :class:`SerialLink` every ``period_s`` of simulation time (a periodic publish event).

    A failed send does not stop the simulation: it is appended to :attr:`failures` and the next period sends
    again. A send blocks the simulation until acknowledged, at most ``(retries + 1) x ack_timeout``."""

    def __init__(self, link: SerialLink, period_s: float = 0.05) -> None:
        super().__init__()
        self.link = link
        self.failures: list[SendFailure] = []
        self.DeclareVectorInputPort("q_commanded", len(link.limits.joints))
        self.DeclarePeriodicPublishEvent(period_s, 0.0, self._send)

    def _send(self, context: Context) -> None:
        q = self.get_input_port().Eval(context)
        try:
            self.link.send(q)
        except ServoLimitError as e:
            self.failures.append(SendFailure(context.get_time(), "limits", str(e)))
        except LinkError as e:
            self.failures.append(SendFailure(context.get_time(), e.kind, str(e)))
