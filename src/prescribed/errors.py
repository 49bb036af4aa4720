"""Errors raised at the configuration edge."""

from __future__ import annotations


class ScenarioError(ValueError):
    """An invalid scenario: ``field`` is the dotted key, ``message`` the rule broken."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}" if field else message)
        self.field = field
        self.message = message
