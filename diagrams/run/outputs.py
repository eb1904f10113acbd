"""Writing a run's outputs into a directory (the files are listed in the README)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from baxter_nash.diagrams.run.departures import departures
from baxter_nash.diagrams.run.figures import make_figures
from baxter_nash.diagrams.run.output_dir import OutputError
from baxter_nash.diagrams.scenario import dump_scenario


def writing(name, write):
    try:
        return write()
    except OSError as exc:
        raise OutputError(f"{name}: could not be written: {exc.strerror or exc}") from None


def write_outputs(result, out_dir, replay=False):
    """metrics.json, timeseries.npz, config.yaml, departures.txt, figures/ (and
    replay.html when the run was recorded) into out_dir, which must exist; OutputError
    names the file that could not be written."""
    from baxter_nash.diagrams.loop.replay import finish_replay
    out = Path(out_dir)
    steps = [
        ("metrics.json", lambda p: p.write_text(json.dumps(result.metrics, indent=2) + "\n")),
        ("timeseries.npz", lambda p: np.savez_compressed(p, **result.timeseries())),
        ("config.yaml", lambda p: p.write_text(dump_scenario(result.scenario))),
        ("departures.txt", lambda p: p.write_text(
            "\n".join(f"- {line}" for line in departures(result.loop)) + "\n")),
    ]
    paths = write_files(out, steps)
    paths += writing("figures", lambda: make_figures(result, out / "figures", result.ideal))
    if replay:
        paths.append(writing("replay.html",
                              lambda: finish_replay(result.loop, result, out / "replay.html")))
    return paths


def write_files(out_dir, steps):
    """Each (file name, write(path)) of steps into out_dir; their paths (OutputError
    names a file that could not be written)."""
    out = Path(out_dir)
    for name, write in steps:
        writing(name, lambda: write(out / name))
    return [out / name for name, _ in steps]


def write_json(data, path):
    """Print `data` as JSON and write it to path (its parents made); returns the text."""
    text = json.dumps(data, indent=2)
    print(text)
    target = Path(path)
    writing(str(target), lambda: target.parent.mkdir(parents=True, exist_ok=True))
    writing(str(target), lambda: target.write_text(text + "\n"))
    print(f"wrote {target}")
    return text
