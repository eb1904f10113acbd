"""The controller against a robot in wall-clock time, over Drake's LCM: `robot` (the
twin's arm and hardware behind Baxter's torque-mode interface), `drive` (the scenario's
controller, its inputs and outputs LCM messages), the loop's timing and their outputs."""
