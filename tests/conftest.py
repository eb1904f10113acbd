"""The figures the tests measure, printed at the end of the session: the closing notes and
the README quote them from `pytest` runs (e.g. `pytest tests/test_twin.py`)."""

import pytest

_FIGURES = []


@pytest.fixture
def measured(request):
    """measured(label, value): keep a figure this test measured, to print at the end."""
    def keep(label, value):
        _FIGURES.append((request.node.name, label, value))
    return keep


def _text(value):
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    return str(value)


def pytest_terminal_summary(terminalreporter):
    if not _FIGURES:
        return
    terminalreporter.section("measured figures")
    for test, label, value in _FIGURES:
        terminalreporter.write_line(f"{test}: {label} = {_text(value)}")
