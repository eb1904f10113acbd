"""The effort budget the design choices are judged against, computed from the arm model."""

import numpy as np


def acceleration_budget(plant, arm, share=1.0, samples=300, seed=0):
    """Per joint, share of the effort limit over the largest mass-matrix row sum seen at
    `samples` random postures within the limits (rad/s^2)."""
    from baxter_nash import models
    ctx = plant.CreateDefaultContext()
    lim = models.arm_limits(plant, arm)
    rng = np.random.default_rng(seed)
    rows = np.zeros(plant.num_velocities())
    for _ in range(samples):
        plant.SetPositions(ctx, rng.uniform(lim["lower"], lim["upper"]))
        rows = np.maximum(rows, np.abs(plant.CalcMassMatrix(ctx)).sum(axis=1))
    return share * lim["effort"] / rows
