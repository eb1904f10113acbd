"""Joint backlash seen by the sensors: a dead band (play) between the link and its encoder.

The sensed position follows the link only once the link has crossed the play: with
half-width b, y = clamp(y_prev, q - b, q + b) (the play, or backlash, operator). Baxter's
joint sensors are not documented to sit on either side of the gears; modelling the
play on the sensed position is what turns it into the tracking errors that "do not
converge" (the paper's words) under position feedback, without a motor-side state.

Built from Drake's C++ primitives: the store y_prev is a discrete LinearSystem (x+ = u,
y = x, updated every `period`, starting at `initial_position`), and
y = q + Saturation_[-b, b](y_prev - q). The output is a direct function of q and the
store, so it is exact at every sample whatever order Drake updates the discrete states
of an instant in.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LinearSystem, MatrixGain, Multiplexer, Saturation


class Backlash(Diagram):
    """Input `position` q; output `sensed_position` y (the play operator, half-width b)."""

    def __init__(self, half_width, period, initial_position):
        super().__init__()
        self.half_width = np.array(half_width, dtype=float)
        n = self.half_width.size
        I, Z = np.eye(n), np.zeros((n, n))
        b = DiagramBuilder()
        store = b.AddNamedSystem("store", LinearSystem(Z, I, I, Z, time_period=period))
        store.configure_default_state(np.asarray(initial_position, dtype=float))
        pair = b.AddNamedSystem("store_and_position", Multiplexer([n, n]))
        offset = b.AddNamedSystem("store_minus_position", MatrixGain(np.hstack([I, -I])))
        play = b.AddNamedSystem("play", Saturation(-self.half_width, self.half_width))
        both = b.AddNamedSystem("position_and_play", Multiplexer([n, n]))
        sensed = b.AddNamedSystem("sensed", MatrixGain(np.hstack([I, I])))
        b.Connect(store.get_output_port(), pair.get_input_port(0))
        b.Connect(pair.get_output_port(), offset.get_input_port())
        b.Connect(offset.get_output_port(), play.get_input_port())
        b.Connect(play.get_output_port(), both.get_input_port(1))
        b.Connect(both.get_output_port(), sensed.get_input_port())
        b.Connect(sensed.get_output_port(), store.get_input_port())
        b.ExportInput(pair.get_input_port(1), "position")
        b.ConnectInput("position", both.get_input_port(0))
        b.ExportOutput(sensed.get_output_port(), "sensed_position")
        b.BuildInto(self)
        self.position = self.get_input_port(0)
        self.sensed_position = self.get_output_port(0)
