"""``drake-grasp stream``: replay a planned 5-DOF joint trajectory to the arm's microcontroller over the serial link
(:mod:`drake_grasp.control.serial_link`), or to a simulated microcontroller on a pty pair."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from drake_grasp.campaigns.report import markdown_table
from drake_grasp.control.joint_trajectory import load_trajectory
from drake_grasp.control.serial_link import (
    LinkError,
    SerialLink,
    ServoLimitError,
    SimulatedMicrocontroller,
    arm5_servo_limits,
    round_trip_s,
    stream_trajectory,
)
from drake_grasp.errors import UserError


@dataclass(frozen=True)
class LinkOptions:
    """The link's settings from the command line."""

    baud: int = 9600
    rate_hz: float = 20.0
    ack_timeout: float = 0.1
    retries: int = 3
    settle_s: float = 0.0  # wait after opening the port (an Arduino resets when it opens)

    def check(self, joint_count: int) -> None:
        """A :class:`UserError` naming the option that cannot work."""
        for option, value in (("--baud", self.baud), ("--rate", self.rate_hz), ("--ack-timeout", self.ack_timeout)):
            if not value > 0:
                raise UserError(f"{option} must be positive (got {value:g})")
        if self.retries < 0 or self.settle_s < 0:
            raise UserError(f"--retries and --settle must be >= 0 (got {self.retries}, {self.settle_s:g})")
        line = round_trip_s(joint_count, self.baud)
        if self.ack_timeout <= line:
            raise UserError(f"--ack-timeout {self.ack_timeout:g} s is shorter than a frame's round trip at "
                            f"{self.baud} baud ({line:.3f} s)")
        if self.rate_hz * line > 1:
            raise UserError(f"--rate {self.rate_hz:g} Hz is more than {self.baud} baud carries "
                            f"({1 / line:.0f} frames a second)")


def run_stream(trajectory_path: Path, port: str | None, options: LinkOptions) -> tuple[dict[str, Any], str]:
    """Stream the trajectory file to ``port`` (None: a simulated microcontroller); the report's fields and body.

    The file is checked whole (format, the arm's joints, every angle within its servo's limits) before the
    port is opened. A link failure does not raise: it is the report's ``"failure"``."""
    limits = arm5_servo_limits()
    options.check(len(limits.joints))
    in_file = load_trajectory(trajectory_path)
    try:
        trajectory = in_file.reordered(limits.joints)
    except ValueError as e:
        raise UserError(f"{trajectory_path}: joints: {e}") from None
    for k, row in enumerate(trajectory.positions):
        try:
            limits.check(row)
        except ServoLimitError as e:
            raise UserError(f"{trajectory_path}: positions[{k}][{in_file.joints.index(e.joint)}] = {e.value:.6g} rad "
                            f"({e.joint}) is outside the servo limits [{e.lower:.6g}, {e.upper:.6g}]") from None
    simulated = SimulatedMicrocontroller(limits) if port is None else None
    url = simulated.port if simulated else port
    try:
        try:
            link = SerialLink(url, limits, baud=options.baud, ack_timeout=options.ack_timeout, retries=options.retries)
        except LinkError as e:
            raise UserError(f"--port {e}") from None
        with link:
            time.sleep(options.settle_s)
            report = stream_trajectory(link, trajectory, options.rate_hz)
        received = simulated.received if simulated else None
    finally:
        if simulated:
            simulated.close()
    fields: dict[str, Any] = {
        "trajectory": str(trajectory_path), "port": "simulated" if simulated else port, "baud": options.baud,
        "rate_hz": options.rate_hz, "ack_timeout_s": options.ack_timeout, "retries_allowed": options.retries,
        "joints": list(limits.joints), "duration_s": float(trajectory.times[-1] - trajectory.times[0]),
        "round_trip_ms": round(round_trip_s(len(limits.joints), options.baud) * 1000, 3), **report.to_json(),
    }
    if received is not None:
        sent = trajectory.sample(options.rate_hz)[1][:report.frames_acked]
        fields["received_frames"] = len(received)
        fields["received_max_error_rad"] = float(np.max(np.abs(received - sent), initial=0.0))
    return fields, _markdown(fields)


def _markdown(fields: dict[str, Any]) -> str:
    outcome = ("every sample acknowledged" if fields["failure"] is None
               else f"stopped at sample {fields['failure']['sample']}: {fields['failure']['message']}")
    rows = [[name, fields[name]] for name in ("port", "baud", "rate_hz", "duration_s", "samples", "frames_acked",
                                              "attempts", "retries", "max_lateness_ms", "round_trip_ms")]
    rows += [[name, fields[name]] for name in ("received_frames", "received_max_error_rad") if name in fields]
    return (f"Trajectory `{fields['trajectory']}` streamed to {fields['port']}: {outcome}.\n\n"
            + markdown_table(["", "value"], rows))
