"""The layers import downwards only (README, "Layout"), and the library has no string test
of the world, no `hardware is None` and no literal joint count."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RANK = {"analysis": 0, "systems": 0, "models": 0, "diagrams.config": 1, "diagrams.arm": 2,
        "diagrams.controllers": 2, "diagrams.hardware": 2, "diagrams.world": 2,
        "diagrams.scenario": 3, "diagrams.loop": 4, "diagrams.run": 5,
        "diagrams.stability": 6, "diagrams.realtime": 6, "diagrams.campaign": 7, "diagrams.studies": 7,
        "diagrams.identification": 7,
        "diagrams.cli": 8}
LIBRARY = ("analysis", "systems", "models", "diagrams")


def _layer(module):
    parts = module.split(".")
    return next((".".join(parts[:n]) for n in (2, 1) if ".".join(parts[:n]) in RANK), None)


def _library_files():
    return [f for top in LIBRARY for f in (ROOT / top).rglob("*.py")]


def _imports(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("baxter_nash."):
            yield node.module[len("baxter_nash."):], node.lineno
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("baxter_nash."):
                    yield a.name[len("baxter_nash."):], node.lineno


def test_every_layer_imports_only_the_layers_below_it():
    upward = []
    for f in _library_files():
        module = ".".join(f.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
        mine = _layer(module)
        for other, line in _imports(ast.parse(f.read_text())):
            theirs = _layer(other)
            if mine and theirs and RANK[theirs] > RANK[mine]:
                upward.append(f"{f.relative_to(ROOT)}:{line} imports {other}")
    assert upward == []


def test_no_string_test_of_the_world_no_absent_hardware_no_literal_joint_count():
    patterns = {r"world\s*[!=]=\s*[\"']": "a string test of the world",
                r"hardware\s+is\s+(not\s+)?None": "an absent hardware slot",
                r"\bn(_joints)?\s*=\s*7\b|\(0\.\d+,\)\s*\*\s*7|[^*]\*\s*7\b": "a literal joint count"}
    found = []
    for f in _library_files():
        for k, line in enumerate(f.read_text().splitlines(), 1):
            for pattern, what in patterns.items():
                if re.search(pattern, line.split("#")[0]):
                    found.append(f"{f.relative_to(ROOT)}:{k}: {what}: {line.strip()}")
    assert found == []
