"""Baxter's stock torque-mode behaviour: joint springs and dampers on top of gravity
compensation (Rethink's joint_torque_springs example)."""

import typing
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.controllers import PidController
from pydrake.systems.primitives import Demultiplexer

from baxter_nash import models

from baxter_nash.diagrams.controllers.gravity import add_plus_gravity
from baxter_nash.diagrams.config.yaml_schema import ConfigError
from baxter_nash.diagrams.controllers.base import ControllerOutputs, pd_design
from baxter_nash.diagrams.config.validators import check_gains
from baxter_nash.diagrams.controllers.nash import Nash, validate_borrowed_game

GAINS = ("rethink", "matched", "given")


@dataclass
class PDGravity:
    """tau = kp (q_des - q) + kd (v_des - v) (+ g(q) when the robot does not add it).

    gains: "rethink" (the stiffness and damping of Rethink's torque example, Baxter's
    description's spring_stiffness and spring_damping),
    "matched" (per joint, the bandwidth of `matched`'s Nash gains at the home posture:
    kp = M_kk (K_a + K_b alpha)_k, kd = M_kk K_b,k), or "given" (kp, kd in N m / rad
    and N m s / rad). No feedforward: the stock behaviour is a spring to q_des.
    """

    gains: str = "rethink"
    kp: typing.Optional[list[float]] = None
    kd: typing.Optional[list[float]] = None
    matched: Nash = field(default_factory=Nash)

    def validate(self, prefix, n_joints):
        n = n_joints
        if self.gains not in GAINS:
            raise ConfigError(f"{prefix}.gains: {self.gains!r} is invalid; choose one of "
                              f"{', '.join(GAINS)}")
        if self.gains == "given":
            check_gains(f"{prefix}.kp", self.kp, n, allow_zero=False)
            check_gains(f"{prefix}.kd", self.kd, n)
        elif self.kp is not None or self.kd is not None:
            raise ConfigError(f"{prefix}.kp: gains {self.gains!r} sets them; write gains: given "
                              "to give kp and kd")
        if self.gains == "matched":
            validate_borrowed_game(self.matched, f"{prefix}.matched", "PDGravity", n_joints)
        return self

    def validate_arm(self, prefix, arm):
        if self.gains == "rethink" and not arm.spring_stiffness:
            raise ConfigError(f"{prefix}.gains: 'rethink' is invalid on the arm {arm.name}; "
                              "Rethink's joint springs are Baxter's; use matched or given")
        if self.gains == "matched":
            self.matched.validate_arm(f"{prefix}.matched", arm)
        return self

    def joint_gains(self, model, duration=24.0, arm=models.BAXTER):
        """(kp, kd) in N m / rad and N m s / rad."""
        if self.gains == "rethink":
            return np.array(arm.spring_stiffness), np.array(arm.spring_damping)
        if self.gains == "given":
            return np.asarray(self.kp, dtype=float), np.asarray(self.kd, dtype=float)
        kp, kd = self.matched.equivalent_pd(duration, arm)
        m = np.diag(_mass_matrix(model, arm))
        return m * kp, m * kd

    def add_to(self, builder, inputs):
        n = inputs.n
        kp, kd = self.joint_gains(inputs.model_with_gravity, inputs.duration, inputs.arm)
        pid = builder.AddNamedSystem("joint_springs", PidController(kp, np.zeros(n), kd))
        split = builder.AddNamedSystem("desired_state", Demultiplexer([2 * n, n]))
        builder.Connect(inputs.desired, split.get_input_port())
        builder.Connect(split.get_output_port(0), pid.get_input_port_desired_state())
        builder.Connect(inputs.state, pid.get_input_port_estimated_state())
        torque = pid.get_output_port_control()
        if not inputs.gravity_by_hardware:
            torque = add_plus_gravity(builder, inputs.model, inputs.state, torque,
                                      "gravity_compensation", "springs_and_gravity")
        return ControllerOutputs(torque=torque, includes_gravity=not inputs.gravity_by_hardware,
                                 design=self.design(inputs.model_with_gravity, inputs.duration,
                                                    inputs.arm))

    def design(self, model, duration, arm=models.BAXTER):
        """e1'' = -M^-1 (kp e1 + (kd + D) e1'), M at the home posture, D the joints' own
        damping, on the controller's model plant (with gravity)."""
        kp, kd = self.joint_gains(model, duration, arm)
        damping = models.arm_limits(model, _arm_instance(model, arm), arm)["damping"]
        return pd_design(kp, kd, _mass_matrix(model, arm), damping)

    def label(self):
        return f"PDGravity ({self.gains})"


def _arm_instance(model, arm):
    return model.GetModelInstanceByName(arm.instance_name)


def _mass_matrix(model, arm):
    ctx = model.CreateDefaultContext()
    model.SetPositions(ctx, arm.home)
    return model.CalcMassMatrix(ctx)
