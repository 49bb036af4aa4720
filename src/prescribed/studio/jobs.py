"""The work behind each API route, as run in the worker process (see :mod:`.worker`).

Each job takes the page state, the served files and the folder searched for
``module:Class`` laws, and returns what the route sends (JSON-ready data,
TOML text or CSV bytes).
"""

from __future__ import annotations

import time

from . import documents, forms, runs

#: Header of the downloaded scenario file.
TOML_HEADER = ("Written by `prescribed studio`: every parameter of the law as the page ran it; "
               "`prescribed run` on this file gives the metrics the page showed.")  # fmt: skip


def form(state, served, folder) -> dict:
    return forms.page_form(state, served, folder)


def simulate(state, served, folder) -> dict:
    started = time.perf_counter()
    out = runs.simulate_page(runs.prepare(state, served, folder))
    out["elapsed_ms"] = 1e3 * (time.perf_counter() - started)
    return out


def scenario_toml(state, served, folder) -> str:
    """The first controller's document, its ``[controller]`` table holding every parameter."""
    import dataclasses

    from ..scenario.laws import controller_table

    prepared = runs.prepare(state, served, folder)
    law = prepared.scenarios[0].controller
    given = {f.name for f in dataclasses.fields(law) if f.init}
    table = controller_table(law)
    document = dict(prepared.documents[0])
    document["controller"] = {k: v for k, v in table.items()
                              if k == "kind" or (k in given and v is not None)}  # fmt: skip
    return documents.toml_text(document, TOML_HEADER)


def trajectory(state, served, folder) -> bytes:
    return runs.trajectory_csv(runs.prepare(state, served, folder).scenarios[0])


def monte_carlo(state, served, folder) -> dict:
    prepared = runs.prepare(state, served, folder)
    return runs.monte_carlo(prepared.scenarios[0], state.get("runs", runs.MONTE_CARLO_RUNS))


def warm(state, served, folder) -> None:
    """Compile (or load) the loop and law of ``state`` before the page asks."""
    runs.simulate_page(runs.prepare(state, served, folder))
