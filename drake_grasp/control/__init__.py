"""Joint-level control of the robots: PD gains on the plant's actuators and the command interface."""
