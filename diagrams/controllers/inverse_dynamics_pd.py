"""Drake's C++ InverseDynamicsController: computed torque with per-joint PD gains."""


import typing
from dataclasses import dataclass

import numpy as np
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.primitives import Demultiplexer

from baxter_nash import models
from baxter_nash.diagrams.config.yaml_schema import ConfigError
from baxter_nash.diagrams.controllers.base import ControllerOutputs, pd_design
from baxter_nash.diagrams.controllers.nash import Nash, validate_borrowed_game
from baxter_nash.diagrams.config.validators import check_gains


@dataclass
class InverseDynamicsPD:
    """tau = ID(q, v, vdot_des + kp (q_des - q) + kd (v_des - v)), Drake's C++ controller.

    kp, kd: per-joint gains (1/s^2, 1/s); or matched: a Nash game whose summed gains
    [K_a, K_b] give kp = K_a + K_b alpha, kd = K_b, which tracks exactly as that game
    does (the gains must not couple joints).
    """

    kp: typing.Optional[list[float]] = None
    kd: typing.Optional[list[float]] = None
    matched: typing.Optional[Nash] = None

    def validate(self, prefix, n_joints):
        if self.matched is not None:
            if self.kp is not None or self.kd is not None:
                raise ConfigError(f"{prefix}.matched: give either matched or kp and kd, not "
                                  "both")
            validate_borrowed_game(self.matched, f"{prefix}.matched", "InverseDynamicsPD",
                                   n_joints)
            return self
        if self.kp is None and self.kd is None:
            raise ConfigError(f"{prefix}: InverseDynamicsPD needs kp and kd (per joint), or "
                              "matched: {preset: paper} for a Nash game's equivalent gains")
        check_gains(f"{prefix}.kp", self.kp, n_joints, allow_zero=False)
        check_gains(f"{prefix}.kd", self.kd, n_joints)
        return self

    def validate_arm(self, prefix, arm):
        if self.matched is not None:
            self.matched.validate_arm(f"{prefix}.matched", arm)
        return self

    def gains(self, duration, arm=models.BAXTER):
        if self.matched is not None:
            return self.matched.equivalent_pd(duration, arm)
        return np.asarray(self.kp, dtype=float), np.asarray(self.kd, dtype=float)

    def add_to(self, builder, inputs):
        kp, kd = self.gains(inputs.duration, inputs.arm)
        n = inputs.n
        idc = builder.AddNamedSystem("inverse_dynamics_controller", InverseDynamicsController(
            inputs.model, kp=kp, ki=np.zeros(n), kd=kd, has_reference_acceleration=True))
        split = builder.AddNamedSystem("desired_state", Demultiplexer([2 * n, n]))
        builder.Connect(inputs.desired, split.get_input_port())
        builder.Connect(split.get_output_port(0), idc.get_input_port_desired_state())
        builder.Connect(inputs.vdot_desired, idc.get_input_port_desired_acceleration())
        builder.Connect(inputs.state, idc.get_input_port_estimated_state())
        return ControllerOutputs(torque=idc.get_output_port_control(),
                                 includes_gravity=not inputs.gravity_by_hardware,
                                 design=self.design(inputs.model, inputs.duration, inputs.arm))

    def design(self, model, duration, arm=models.BAXTER):
        """e1'' = -(kp e1 + kd e1'): the computed-torque PD's design (model-free)."""
        return pd_design(*self.gains(duration, arm))

    def label(self):
        return f"InverseDynamicsPD ({'matched' if self.matched else 'given'})"
