"""Scenario files: TOML → validated schema → parameter objects. Strings end here."""

from ..errors import ScenarioError
from .document import read_document
from .schema import Scenario, describe_error, load_scenario, parse_scenario
from .shipped import packaged_scenario, shipped_scenarios

__all__ = [
    "Scenario",
    "ScenarioError",
    "describe_error",
    "load_scenario",
    "packaged_scenario",
    "parse_scenario",
    "read_document",
    "shipped_scenarios",
]
