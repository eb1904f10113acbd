"""The controller slot is open: a controller defined here runs through the package's builder,
and a scenario file selects Drake's InverseDynamicsPD, matched, through `baxter-nash run`."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.controllers import InverseDynamics, PidController
from pydrake.systems.primitives import Adder, Demultiplexer

from baxter_nash import diagrams
from baxter_nash.diagrams import Scenario
from baxter_nash.diagrams import cli
from baxter_nash.diagrams.controllers import ControllerOutputs


@dataclasses.dataclass
class SpringsAndGravity:
    """A throwaway controller: tau = kp (q_des - q) + kd (v_des - v) + g(q), from Drake's
    PidController and InverseDynamics in gravity-compensation mode; per joint
    kp = w^2 M_kk and kd = 2 w M_kk at the home posture (critically damped at w)."""

    w: float = 6.0

    def validate(self, prefix, n_joints):
        return self

    def label(self):
        return f"springs and gravity at {self.w:g} rad/s"

    def gains(self, model):
        ctx = model.CreateDefaultContext()
        model.SetPositions(ctx, diagrams.initial_state(Scenario(), constant_home())[:7])
        m = np.diag(model.CalcMassMatrix(ctx))
        return self.w**2 * m, 2 * self.w * m

    def add_to(self, builder, inputs):
        n = inputs.n
        kp, kd = self.gains(inputs.model)
        pid = builder.AddSystem(PidController(kp, np.zeros(n), kd))
        builder.Connect(inputs.state, pid.get_input_port_estimated_state())
        desired_state = builder.AddSystem(Demultiplexer([2 * n, n]))
        builder.Connect(inputs.desired, desired_state.get_input_port())
        builder.Connect(desired_state.get_output_port(0), pid.get_input_port_desired_state())
        gravity = builder.AddSystem(InverseDynamics(
            inputs.model, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
        gravity.plant_model = inputs.model
        builder.Connect(inputs.state, gravity.get_input_port_estimated_state())
        total = builder.AddSystem(Adder(2, n))
        builder.Connect(pid.get_output_port_control(), total.get_input_port(0))
        builder.Connect(gravity.get_output_port_generalized_force(), total.get_input_port(1))
        return ControllerOutputs(torque=total.get_output_port(), logs={},
                                 includes_gravity=True)


def constant_home():
    from baxter_nash import models
    from baxter_nash.systems import SmoothJointTrajectory
    return SmoothJointTrajectory.constant(models.ARM.home)


def test_a_controller_from_outside_the_package_runs_through_the_builder():
    controller = SpringsAndGravity()
    run = diagrams.simulate(Scenario(controller=controller))
    assert run.status.ok
    assert run.metrics["controller"] == "SpringsAndGravity"
    assert run.metrics["final_error_max_rad"] < 0.5 * run.scenario.initial_error
    # The torque the arm got is this controller's law, evaluated independently here.
    plant = run.loop.plant
    ctx = plant.CreateDefaultContext()
    kp, kd = controller.gains(run.loop.controller_model)
    for k in (100, 900, 1700):
        plant.SetPositionsAndVelocities(ctx, np.concatenate([run.q[k], run.v[k]]))
        g = -plant.CalcGravityGeneralizedForces(ctx)
        ref = kp * (run.q_des[k] - run.q[k]) + kd * (run.v_des[k] - run.v[k]) + g
        np.testing.assert_allclose(run.tau[k], ref, rtol=1e-9, atol=1e-9)
    # The robot's own gravity compensation refuses it: it includes g(q) already.
    twin = Scenario(controller=SpringsAndGravity(), hardware=diagrams.Hardware(gravity_compensation="robot"))
    with pytest.raises(diagrams.ConfigError, match="double compensation"):
        diagrams.build_closed_loop(twin)


def test_scenario_file_selects_matched_inverse_dynamics_pd(tmp_path, capsys, measured):
    nash = tmp_path / "nash.yaml"
    nash.write_text("controller: !Nash {preset: paper}\nduration: 8.0\n")
    pd = tmp_path / "pd.yaml"
    pd.write_text("controller: !InverseDynamicsPD\n  matched: {preset: paper}\nduration: 8.0\n")
    for name, path in (("nash", nash), ("pd", pd)):
        assert cli.main(["run", "--config", str(path), "--no-replay",
                         "--out", str(tmp_path / name)]) == 0
    capsys.readouterr()
    a = np.load(tmp_path / "nash" / "timeseries.npz")
    b = np.load(tmp_path / "pd" / "timeseries.npz")
    np.testing.assert_array_equal(a["t"], b["t"])
    measured("max |q_Nash - q_IDPD matched| over 8 s (rad)", np.max(np.abs(a["q"] - b["q"])))
    assert np.max(np.abs(a["q"] - b["q"])) <= 1e-6
    assert "u1" in a.files and "u1" not in b.files
