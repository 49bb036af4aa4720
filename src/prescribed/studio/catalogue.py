"""What a request may name: the laws, signal classes and files the studio found itself.

The laws are the built-in kinds, the installed entry points (group
``prescribed.controllers``), the ``module:Class`` classes decorated with
``@law`` in the ``.py`` files of the served folders, found by reading the
files (:mod:`ast`, nothing is imported), and the kinds the served scenario
files name. Signal classes (``[reference]``, ``[disturbance]``) likewise,
decorated with ``@reference``; a flight's ``[trajectory]``, ``[position]`` and
``[wind]`` classes likewise, decorated with ``@trajectory``, ``@position`` and
``@wind``. :func:`check_documents` refuses anything else before a document is
parsed, so that no request makes the studio import a module. Files a document
names (a signal's ``file``, a CSV trajectory's ``path``) must be regular files
under the served folder and at most
:data:`~prescribed.studio.documents.MAX_UPLOAD_BYTES` long, and a CSV
trajectory may not raise its ``max_bytes`` above that.
"""

from __future__ import annotations

import ast
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path

from ..scenario.flight import is_flight
from .documents import MAX_UPLOAD_BYTES, Base, PageError

#: Most ``.py`` files read per folder, and the largest one read, bytes.
MAX_MODULES, MAX_MODULE_BYTES = 500, 1 << 20
#: The tables whose ``kind`` may name a ``module:Class`` signal, and keys naming files.
SIGNAL_TABLES, FILE_KEYS = ("reference", "disturbance"), ("file",)
#: A flight's tables whose ``kind`` may name a ``module:Class`` block, and their decorators.
FLIGHT_TABLES = {"trajectory": "trajectory", "position": "position", "wind": "wind"}


def _modules(folder: Path) -> list[Path]:
    try:
        entries = sorted(os.scandir(folder), key=lambda e: e.name)
    except OSError:
        return []
    return [
        Path(e.path)
        for e in entries
        if e.name.endswith(".py")
        and e.name[:-3].isidentifier()
        and e.is_file(follow_symlinks=False)
    ][:MAX_MODULES]


def signature(folders) -> tuple:
    """What changes when a ``.py`` file of ``folders`` is added, edited or removed."""
    out = []
    for folder in folders:
        for path in _modules(folder):
            try:
                info = path.stat()
            except OSError:
                continue
            out.append((str(path), info.st_mtime_ns, info.st_size))
    return tuple(out)


def _decorator_name(node: ast.expr) -> str:
    if isinstance(node, ast.Call):
        node = node.func
    if isinstance(node, ast.Attribute):
        return node.attr
    return node.id if isinstance(node, ast.Name) else ""


def decorated_classes(path: Path) -> dict[str, set[str]]:
    """Top-level classes of a module file by decorator name (``law``, ``reference``)."""
    try:
        if path.stat().st_size > MAX_MODULE_BYTES:
            return {}
        tree = ast.parse(path.read_bytes(), filename=str(path))
    except (OSError, SyntaxError, ValueError):
        return {}
    out: dict[str, set[str]] = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            for decorator in node.decorator_list:
                out.setdefault(_decorator_name(decorator), set()).add(node.name)
    return out


@dataclass(frozen=True)
class Catalogue:
    """The law kinds and signal kinds requests may name (``module:Class`` or registered)."""

    laws: frozenset[str]
    signals: frozenset[str]
    offered: tuple[str, ...]  # the laws the page lists, in order
    #: The ``module:Class`` kinds of each flight table (:data:`FLIGHT_TABLES`) found.
    blocks: dict = field(default_factory=dict)


def find(folders, served: dict[str, Base]) -> Catalogue:
    """The :class:`Catalogue` of the served files and the ``.py`` files of ``folders``."""
    from ..control.registry import BUILTIN, plugins

    found_laws, found_signals = [], []
    blocks: dict[str, list[str]] = {section: [] for section in FLIGHT_TABLES}
    for folder in folders:
        for path in _modules(folder):
            classes = decorated_classes(path)
            found_laws += [f"{path.stem}:{c}" for c in sorted(classes.get("law", ()))]
            found_signals += [f"{path.stem}:{c}" for c in sorted(classes.get("reference", ()))]
            for section, decorator in FLIGHT_TABLES.items():
                blocks[section] += [f"{path.stem}:{c}" for c in sorted(classes.get(decorator, ()))]
    named_laws, named_signals = [], []
    for base in served.values():
        doc = base.document
        for section in FLIGHT_TABLES:
            table = doc.get(section)
            if isinstance(table, dict) and isinstance(table.get("kind"), str):
                blocks[section].append(table["kind"])
        table = doc.get("controller")
        if isinstance(table, dict) and isinstance(table.get("kind"), str):
            named_laws.append(_inner(table["kind"]))
        for section in SIGNAL_TABLES:
            table = doc.get(section)
            if isinstance(table, dict) and isinstance(table.get("kind"), str):
                named_signals.append(table["kind"])
    offered = [k for k in BUILTIN if k != "none"]
    for kind in [*plugins(), *named_laws, *found_laws]:
        if kind not in offered and kind not in BUILTIN:
            offered.append(kind)
    return Catalogue(
        frozenset([*BUILTIN, *offered]),
        frozenset(found_signals + named_signals),
        tuple(offered),
        {k: frozenset(v) for k, v in blocks.items()},
    )


def _inner(kind: str) -> str:
    """A kind without its ``+eso`` / ``+ndo`` observer suffixes."""
    from ..control.registry import OBSERVER_SUFFIXES

    while True:
        base, plus, suffix = kind.rpartition("+")
        if not (plus and f"+{suffix}" in OBSERVER_SUFFIXES):
            return kind
        kind = base


def check_law(kind, catalogue: Catalogue, controller: int | None = None) -> None:
    """Refuse a controller kind outside the catalogue (a non-string is left to the parser)."""
    from ..control.registry import RENAMED

    if not isinstance(kind, str) or kind in RENAMED or _inner(kind) in catalogue.laws:
        return
    raise PageError(
        "controller.kind",
        f"{str(kind)[:80]!r} is not a law this studio offers; "
        f"use one of {', '.join(catalogue.offered)} (a module:Class law must be in "
        "the served folder when the studio starts)",
        controller,
    )


def check_file(section: str, key: str, value, root: Path | None) -> None:
    """Refuse a file outside ``root``, or one that is not a regular file of bounded size."""
    field = f"{section}.{key}"
    if not isinstance(value, str):
        return  # the parser names the type
    if root is None:
        raise PageError(field, "names a file, but the studio serves no folder")
    try:
        path = (root / value).resolve()
        inside = path.is_relative_to(root.resolve())
    except (OSError, ValueError, RuntimeError):
        inside = False
    if not inside:
        raise PageError(field, f"{value[:120]!r} is outside the served folder {root}")
    try:
        info = os.stat(path)
    except OSError as exc:
        raise PageError(field, f"cannot read {value[:120]!r}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(info.st_mode):
        raise PageError(field, f"{value[:120]!r} is not a regular file")
    if info.st_size > MAX_UPLOAD_BYTES:
        raise PageError(
            field,
            f"{value[:120]!r} is larger than the {MAX_UPLOAD_BYTES} byte limit on input files",
        )


def check_documents(
    docs: list[dict], base: Base, catalogue: Catalogue, folder: Path | None
) -> None:
    """Refuse documents naming a law, signal class or file the studio did not find."""
    root = base.folder if base.folder is not None else folder
    for i, doc in enumerate(docs):
        table = doc.get("controller")
        if isinstance(table, dict):
            check_law(table.get("kind"), catalogue, i)
        for section in SIGNAL_TABLES:
            table = doc.get(section)
            if not isinstance(table, dict):
                continue
            kind = table.get("kind")
            if isinstance(kind, str) and ":" in kind and kind not in catalogue.signals:
                raise PageError(
                    f"{section}.kind",
                    f"{kind[:80]!r} is not a signal class this studio found in the served folder",
                )
            for key in FILE_KEYS:
                if key in table:
                    check_file(section, key, table[key], root)
        if is_flight(doc):
            check_flight_tables(doc, catalogue, root)


def check_flight_tables(doc: dict, catalogue: Catalogue, root: Path | None) -> None:
    """Refuse a flight naming a block class the studio did not find, or a CSV trajectory
    outside the served folder, too large, or read with a larger ``max_bytes``."""
    for section in FLIGHT_TABLES:
        table = doc.get(section)
        if not isinstance(table, dict):
            continue
        kind = table.get("kind")
        if isinstance(kind, str) and ":" in kind and kind not in catalogue.blocks.get(section, ()):
            raise PageError(
                f"{section}.kind",
                f"{kind[:80]!r} is not a {section} class this studio found in the served folder",
            )
    table = doc.get("trajectory")
    if isinstance(table, dict) and table.get("kind") == "csv":
        limit = table.get("max_bytes")
        if isinstance(limit, int) and not isinstance(limit, bool) and limit > MAX_UPLOAD_BYTES:
            raise PageError(
                "trajectory.max_bytes",
                f"the studio reads at most "
                f"{MAX_UPLOAD_BYTES} bytes of a trajectory file, got {limit}",
            )
        if "path" in table:
            check_file("trajectory", "path", table["path"], root)
