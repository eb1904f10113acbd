"""The hardware slot: what stands between the controller and the arm (`config`: the
scenario's `hardware:` section; `twin`: the Drake Diagram of its effects)."""

from baxter_nash.diagrams.hardware.config import Hardware

__all__ = ["Hardware"]
