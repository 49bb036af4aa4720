"""The work behind each API route, as run in the worker process (see :mod:`.worker`).

Each job takes the page state, the served files and the folder searched for
``module:Class`` laws, and returns what the route sends (JSON-ready data,
TOML text or CSV bytes).
"""

from __future__ import annotations

import time

from . import documents, forms, runs

#: Header of the downloaded scenario file.
TOML_HEADER = (
    "Written by `prescribed studio`: every parameter of the law (and of a flight's "
    "position controller) as the page ran it; "
    "`prescribed run` on this file gives the metrics the page showed."
)


def form(state, served, folder) -> dict:
    return forms.page_form(state, served, folder)


def simulate(state, served, folder) -> dict:
    started = time.perf_counter()
    out = runs.simulate_page(runs.prepare(state, served, folder))
    out["elapsed_ms"] = 1e3 * (time.perf_counter() - started)
    return out


def _toml_of(prepared, i: int) -> str:
    """Controller ``i``'s document, its ``[controller]`` table holding every parameter."""
    import dataclasses

    from ..scenario.laws import controller_table

    law = prepared.scenarios[i].controller
    given = {f.name for f in dataclasses.fields(law) if f.init}
    table = controller_table(law)
    document = dict(prepared.documents[i])
    document["controller"] = {
        k: v for k, v in table.items() if k == "kind" or (k in given and v is not None)
    }
    if prepared.flight:
        from .flights import position_document

        document["position"] = position_document(prepared.scenarios[i], document)
    header = TOML_HEADER
    if i and prepared.deadline is not None and prepared.scenarios[i].deadline is None:
        header += (
            f"\nThe page read this law's error_at_ts and error_after_ts at "
            f"t = {prepared.deadline:g} s, the first controller's ts; this law has no ts "
            "of its own."
        )
    return documents.toml_text(document, header)


def scenario_toml(state, served, folder) -> str:
    """The first controller's document, its ``[controller]`` table holding every parameter."""
    return _toml_of(runs.prepare(state, served, folder), 0)


def scenarios_zip(state, served, folder) -> bytes:
    """A zip of every controller's document (``<n>-<kind>.toml`` in the page's order, ``:``
    written ``.``), each holding every parameter as the page ran it."""
    import io
    import zipfile

    from ..study.compare import folder_name

    prepared = runs.prepare(state, served, folder)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for i, document in enumerate(prepared.documents):
            kind = document["controller"].get("kind")
            archive.writestr(f"{i + 1}-{folder_name(str(kind))}.toml", _toml_of(prepared, i))
    return buffer.getvalue()


def trajectory(state, served, folder) -> bytes:
    return runs.trajectory_csv(runs.prepare(state, served, folder).scenarios[0])


def monte_carlo(state, served, folder) -> dict:
    prepared = runs.prepare(state, served, folder)
    return runs.monte_carlo(prepared.scenarios[0], state.get("runs", runs.MONTE_CARLO_RUNS))


def warm(state, served, folder) -> None:
    """Compile (or load) the loop and law of ``state`` before the page asks."""
    runs.simulate_page(runs.prepare(state, served, folder))
