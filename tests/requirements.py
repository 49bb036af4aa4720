"""What a test needs besides the ``[test]`` extra: skip with the install line, or fail under CI.

A new user's ``pip install -e ".[test]" && python -m pytest`` has none of the other extras, so
their tests skip, each saying how to install what it needs. ``.ci/run`` then installs every extra
and tool and runs the suite again with ``CI`` set: there a missing requirement fails the test,
so that no check silently stops running.
"""

import importlib.util
import os
import shutil

import pytest


def require(ok: bool, reason: str) -> None:
    """Skip with ``reason`` unless ``ok``; under CI (``CI`` set) a missing requirement fails."""
    if ok:
        return
    if os.environ.get("CI"):
        pytest.fail(f"{reason} (CI is set, so this fails instead of skipping)")
    pytest.skip(reason)


def have(*modules: str) -> bool:
    """Whether every module in ``modules`` can be imported."""
    return all(importlib.util.find_spec(m) is not None for m in modules)


def require_extra(extra: str, *modules: str) -> None:
    """Require the modules of the optional ``extra``, naming the line that installs it."""
    require(
        have(*modules),
        f'needs the [{extra}] extra ({", ".join(modules)}): pip install -e ".[{extra}]"',
    )


def require_compiler() -> None:
    """Require a C compiler (``$CC``, else ``cc``)."""
    require(
        shutil.which(os.environ.get("CC") or "cc") is not None,
        "no C compiler (cc or $CC) is installed: apt-get install gcc",
    )


def require_extra_here(extra: str, *modules: str) -> None:
    """:func:`require_extra` for a whole test module, called before it imports them: the
    module is skipped (or, under CI, fails to collect) when they are missing."""
    if have(*modules):
        return
    reason = f'needs the [{extra}] extra ({", ".join(modules)}): pip install -e ".[{extra}]"'
    if os.environ.get("CI"):
        pytest.fail(f"{reason} (CI is set, so this fails instead of skipping)", pytrace=False)
    pytest.skip(reason, allow_module_level=True)
