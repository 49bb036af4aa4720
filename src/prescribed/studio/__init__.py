"""``prescribed studio``: a local page to tune a law and watch the flight (``[studio]`` extra).

:mod:`.documents` maps the page's state to scenario documents and TOML,
:mod:`.forms` generates the page's fields from a law's dataclass,
:mod:`.runs` simulates what the page draws, :mod:`.jobs` runs it in the
process of :mod:`.worker`, :mod:`.catalogue` says which laws and files a
request may name, :mod:`.guard` which requests reach the app, :mod:`.app` is
the Starlette app and :mod:`.server` starts it.
"""

#: The modules the studio needs beyond the core install (``pip install -e ".[studio]"``).
REQUIRED = ("starlette", "uvicorn")


def missing_requirements() -> list[str]:
    """The studio's optional requirements that are not installed."""
    import importlib.util

    return [name for name in REQUIRED if importlib.util.find_spec(name) is None]
