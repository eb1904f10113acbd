"""baxter_nash: feedback Nash differential-game tracking control of Baxter's arm, in Drake.

The face of the package (README, "Library use"):

    import baxter_nash as bn
    scenario = bn.load_scenario("scenarios/baxter_twin.yaml", overrides=["duration: 8"])
    loop = bn.build_closed_loop(scenario)
    result = bn.simulate(scenario)

Layers (each imports only the ones below it): `diagrams` (the scenario, its slots, the
loop, runs, stability, campaigns, studies, the command line) over `systems` (Drake
LeafSystems for what Drake lacks), `analysis` (numerics on matrices) and `models` (the
arm's description and the scene files). The README's module map lists every module.
"""

import importlib

_FACE = {
    "Scenario": "baxter_nash.diagrams.scenario",
    "load_scenario": "baxter_nash.diagrams.scenario",
    "ConfigError": "baxter_nash.diagrams.config.yaml_schema",
    "build_closed_loop": "baxter_nash.diagrams.loop.closed_loop",
    "ClosedLoop": "baxter_nash.diagrams.loop.closed_loop",
    "simulate": "baxter_nash.diagrams.run.simulate",
    "SimulationResult": "baxter_nash.diagrams.run.simulate",
}

__all__ = sorted(_FACE)


def __getattr__(name):
    """The face's names, imported on first use (so `import baxter_nash.analysis` does not
    build the diagram layer)."""
    if name in _FACE:
        return getattr(importlib.import_module(_FACE[name]), name)
    raise AttributeError(f"module 'baxter_nash' has no attribute {name!r}")
