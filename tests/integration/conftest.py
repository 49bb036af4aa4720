"""Fixtures shared by the integration tests."""

import pytest


@pytest.fixture
def served():
    """The studio's base files, as the server holds them."""
    from prescribed.studio.server import served_files

    return served_files()[0]
