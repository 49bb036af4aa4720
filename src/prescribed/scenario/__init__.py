"""Scenario files: TOML → validated schema → parameter objects. Strings end here."""

from ..errors import ScenarioError
from .document import read_document
from .schema import Scenario, describe_error, load_scenario, parse_scenario

__all__ = ["Scenario", "ScenarioError", "describe_error", "load_scenario", "parse_scenario",
           "read_document"]
