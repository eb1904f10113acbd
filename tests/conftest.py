"""The figures the tests measure, printed at the end of the session: the closing notes and
the README quote them from `pytest` runs (e.g. `pytest tests/test_twin.py`). They travel
with each test's report (its user_properties), so that a run split over pytest-xdist's
workers prints them too."""

import pytest

_FIGURES = []
PREFIX = "measured: "


def _text(value):
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    return str(value)


@pytest.fixture
def measured(request):
    """measured(label, value): keep a figure this test measured, to print at the end."""
    def keep(label, value):
        request.node.user_properties.append((PREFIX + label, _text(value)))
    return keep


def pytest_runtest_logreport(report):
    if report.when != "call":
        return
    for name, value in report.user_properties:
        if str(name).startswith(PREFIX):
            _FIGURES.append((report.nodeid.split("::")[-1], name[len(PREFIX):], value))


def pytest_terminal_summary(terminalreporter):
    if not _FIGURES:
        return
    terminalreporter.section("measured figures")
    for test, label, value in _FIGURES:
        terminalreporter.write_line(f"{test}: {label} = {value}")
