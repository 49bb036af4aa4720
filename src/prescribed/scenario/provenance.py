"""The provenance of running a scenario file: its blocks, the files it reads, the backend."""

from __future__ import annotations

from pathlib import Path

from ..errors import ScenarioError
from ..provenance import provenance, scenario_blocks, scenario_files
from .document import read_document


def scenario_provenance(scenario, path, controllers=()) -> dict[str, str]:
    """:func:`provenance` of running the scenario file ``path`` (parsed as ``scenario``):
    its blocks, or ``controllers`` (classes or instances) in place of its controller."""
    folder = Path(path).resolve().parent
    try:
        files = scenario_files(read_document(path), [folder])
    except (ScenarioError, OSError):  # read once already: the scenario holds what it read
        files = []
    blocks = scenario_blocks(scenario)[1:] + list(controllers or [scenario.controller])
    backend = getattr(scenario.method, "backend", "adaptive")
    return provenance(blocks, files, backend=backend, roots=[folder], lanes=lanes_of(backend))


def lanes_of(backend: str) -> str | None:
    """What the lanes are built for here when ``backend`` may run on them, else None."""
    if backend not in ("auto", "lanes"):
        return None
    from ..sim.backends.lanes import lane_target

    return lane_target()
