"""Calibration of the twin from a robot's joint-state log: the log's CSV layout (`log`),
an excitation trajectory and the twin logging it (`excite`), and the least-squares fit
of the hardware levels from a log (`fit`)."""
