"""Joint-level control of the robots: PD gains on the plant's actuators and the command interface, and the serial
link that streams joint angles to the 5-DOF arm's microcontroller."""
