"""The studio's tests skip without its extra or the browser, except under CI (CI set): then fail."""

import pytest

from tests.requirements import have, require

__all__ = ["have", "require", "served"]


@pytest.fixture
def served():
    from prescribed.studio.server import served_files

    return served_files()[0]
