import os
from pathlib import Path

import numpy as np
import pytest

import prescribed as ps
from prescribed.model.signals import Sinusoid

PAPER_X0 = np.array([0.3, 0.2, -0.4, 0.0, 0.0, 0.0])


def paper_disturbance(enters=ps.DisturbanceInput.TORQUE):
    """d = [-0.5 cos t, 0, -0.5 sin t], Section IV."""
    signal = Sinusoid(amplitude=(-0.5, 0, -0.5), frequency=(1, 0, 1), phase=(np.pi / 2, 0, 0))
    return ps.Disturbance(signal, enters)


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


# .ci/run's two passes: the first (the README's command, no extras) writes the node ids of
# the tests it skipped to $PRESCRIBED_SKIPPED_TO; the second (every extra, CI set) runs only
# the ids listed in $PRESCRIBED_ONLY, so that each test runs once, where it can.
_SKIPPED_TO = os.environ.get("PRESCRIBED_SKIPPED_TO")
_ONLY = os.environ.get("PRESCRIBED_ONLY")


def _note_skip(report) -> None:
    if _SKIPPED_TO and report.skipped and not hasattr(report, "wasxfail"):
        with open(_SKIPPED_TO, "a", encoding="utf-8") as file:
            file.write(report.nodeid + "\n")


def pytest_runtest_logreport(report):
    _note_skip(report)


def pytest_collectreport(report):
    _note_skip(report)  # a module skipped as a whole (require_extra_here)


def _within(nodeid: str, skipped: str) -> bool:
    """Whether test ``nodeid`` is the skipped node ``skipped`` or lies inside it (a module
    or folder)."""
    return nodeid == skipped or nodeid.startswith((skipped + "::", skipped + "/"))


def pytest_collection_modifyitems(config, items):
    if not _ONLY:
        return
    wanted = set(Path(_ONLY).read_text(encoding="utf-8").split("\n")) - {""}
    keep = [item for item in items if any(_within(item.nodeid, w) for w in wanted)]
    kept = {id(item) for item in keep}
    config.hook.pytest_deselected(items=[item for item in items if id(item) not in kept])
    items[:] = keep
