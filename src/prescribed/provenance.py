"""What a result depends on besides its input files: code, data files, versions, backend.

A result (a run, a comparison, a sweep) is a function of its scenario documents
and of everything they reach: the source of each user block (law, observer,
reference, disturbance) and of every user module those import, directly or
through other user modules (helpers in subfolders included); the files a
scenario reads (a waypoints CSV); the package (version and a hash of its own
sources); Numba, NumPy and Python; and the loop backend. :func:`provenance`
returns these as ``{what: digest or version}``; every result folder records
it, a sweep's fingerprint covers it, and :func:`changed` names the first entry
that differs, so that ``--resume`` can refuse to mix rows of two codes.

A *user* module is one with a source file outside this package, the standard
library and the installed packages (``site-packages``). Its reach is found
from its ``import`` statements (read with :mod:`ast`, nested ones included)
and from the modules, functions and classes in its globals; each module is
visited once. The compile cache keys a block more finely, by the code its
function calls (:mod:`prescribed.blocks.digest`), not by the files it reaches.
"""

from __future__ import annotations

import ast
import dataclasses
import hashlib
import platform
import site
import sys
import sysconfig
from collections.abc import Iterable
from functools import cache
from pathlib import Path
from types import ModuleType

_PACKAGE_ROOT = Path(__file__).resolve().parent
_MARKERS = ("__prescribed_law__", "__prescribed_reference__")


@cache
def _installed_roots() -> tuple[Path, ...]:
    """Folders of the standard library and of installed packages."""
    roots = {sysconfig.get_paths().get(k) for k in ("stdlib", "platstdlib", "purelib", "platlib")}
    try:
        roots.update(site.getsitepackages())
    except AttributeError:  # a virtual environment without site.getsitepackages
        pass
    roots.add(site.getusersitepackages())
    return tuple(Path(r).resolve() for r in roots if r)


def user_file(module: ModuleType) -> Path | None:
    """The source file of ``module`` if it is user code, else None (package, stdlib, installed)."""
    name = getattr(module, "__file__", None)
    if not isinstance(name, str) or not name.endswith(".py"):
        return None
    path = Path(name).resolve()
    if not path.is_file() or "site-packages" in path.parts or "dist-packages" in path.parts:
        return None
    if path.is_relative_to(_PACKAGE_ROOT):
        return None
    if any(path.is_relative_to(root) for root in _installed_roots()):
        return None
    return path


def _imported_names(module: ModuleType, path: Path) -> set[str]:
    """Names of the modules ``module``'s import statements bring in (with their parents)."""
    try:
        tree = ast.parse(path.read_bytes(), filename=str(path))
    except (OSError, SyntaxError, ValueError):
        return set()
    package = module.__package__ or ""
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            try:
                base = _resolve("." * node.level + (node.module or ""), package)
            except ValueError:
                continue
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names)  # submodules
    parents = {".".join(n.split(".")[:i]) for n in names for i in range(1, n.count(".") + 1)}
    return {n for n in names | parents if n}


def _resolve(name: str, package: str) -> str:
    import importlib.util

    return importlib.util.resolve_name(name, package) if name.startswith(".") else name


def _referenced_modules(module: ModuleType) -> set[str]:
    """Modules of the module objects, functions and classes in ``module``'s globals."""
    names = set()
    for value in list(vars(module).values()):
        if isinstance(value, ModuleType):
            names.add(value.__name__)
            continue
        try:
            owner = getattr(value, "__module__", None)
        except Exception:  # an object whose attribute lookup raises
            continue
        if isinstance(owner, str) and (callable(value) or isinstance(value, type)):
            names.add(owner)
    return names


def user_modules(names: Iterable[str]) -> dict[Path, ModuleType]:
    """User modules reached from the modules ``names`` (imported ones), by source file."""
    seen: set[str] = set()
    found: dict[Path, ModuleType] = {}
    pending = list(names)
    while pending:
        name = pending.pop()
        if name in seen:
            continue
        seen.add(name)
        module = sys.modules.get(name)
        if module is None:
            continue
        path = user_file(module)
        if path is None:
            continue
        found.setdefault(path, module)
        parent = name.rpartition(".")[0]
        reached = _imported_names(module, path) | _referenced_modules(module)
        pending.extend(n for n in (reached | {parent}) if n and n not in seen)
    return found


def module_files(names: Iterable[str]) -> list[Path]:
    """User source files reached from the modules ``names`` (imported ones), sorted."""
    return sorted(user_modules(names))


def _block_classes(blocks: Iterable) -> list[type]:
    """The classes of ``blocks`` (instances or classes), the blocks they are made from and the
    blocks held in their fields."""
    found: dict[type, None] = {}
    pending = list(blocks)
    while pending:
        obj = pending.pop()
        cls = obj if isinstance(obj, type) else type(obj)
        if cls in found:
            continue
        found[cls] = None
        pending.extend(cls.__dict__.get("__prescribed_depends__", ()))
        if not isinstance(obj, type) and dataclasses.is_dataclass(obj):
            for f in dataclasses.fields(obj):
                value = getattr(obj, f.name, None)
                if any(m in type(value).__dict__ for m in _MARKERS):
                    pending.append(value)
    return list(found)


def block_files(blocks: Iterable) -> list[Path]:
    """User source files reached by ``blocks`` (instances or classes), sorted."""
    return module_files(cls.__module__ for cls in _block_classes(blocks))


def block_modules(blocks: Iterable) -> list[ModuleType]:
    """User modules reached by ``blocks`` (instances or classes), in the order of their files."""
    found = user_modules(cls.__module__ for cls in _block_classes(blocks))
    return [found[path] for path in sorted(found)]


def file_digest(path) -> str:
    """SHA-256 of a file's bytes (16 hex digits); ``"missing"`` if it cannot be read."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    except OSError:
        return "missing"


def closure_digest(cls: type) -> str:
    """Hash of the package's sources and of every user file block ``cls`` reaches (16 hex
    digits): the files a result of the block depends on, as :func:`provenance` lists them."""
    from ._jit import source_digest

    digest = hashlib.sha256(source_digest().encode())
    for path in block_files([cls]):
        digest.update(str(path).encode())
        digest.update(file_digest(path).encode())
    return digest.hexdigest()[:16]


def scenario_files(document: dict, folders: Iterable = ()) -> list[Path]:
    """The data files a scenario document reads (a waypoints CSV), as :mod:`.scenario` finds
    them: relative to the first of ``folders``."""
    folders = [Path(f) for f in folders]
    files = []
    table = document.get("reference") if isinstance(document, dict) else None
    if isinstance(table, dict) and table.get("kind") == "waypoints":
        name = table.get("file")
        if isinstance(name, str):
            path = Path(name)
            if not path.is_absolute() and folders:
                path = folders[0] / path
            files.append(path.resolve())
    return files


def scenario_blocks(scenario) -> list:
    """The blocks a parsed scenario runs: controller, reference, disturbance signal (a
    flight's: law, position controller, trajectory and wind)."""
    blocks = getattr(scenario, "blocks", None)  # a flight scenario lists its own
    if blocks is not None:
        return list(blocks)
    return [scenario.controller, scenario.reference, scenario.disturbance.signal]


def _label(path: Path, roots: Iterable) -> str:
    """``path`` relative to the first of ``roots`` holding it, else absolute."""
    for root in roots:
        try:
            return path.relative_to(Path(root).resolve()).as_posix()
        except ValueError:
            continue
    return str(path)


def provenance(
    blocks: Iterable = (),
    files: Iterable = (),
    backend: str | None = None,
    roots: Iterable = (),
    lanes: str | None = None,
) -> dict[str, str]:
    """What a result depends on besides its documents: ``{what: digest or version}``.

    Parameters
    ----------
    blocks : iterable of block instances or classes
        Every law, reference and disturbance the result runs.
    files : iterable of path
        The data files its scenarios read.
    backend : str, optional
        The loop backend asked for (``"auto"``, ``"numba"``, ``"lanes"``).
    roots : iterable of path
        Folders that file names are given relative to (the first holding a file).
    lanes : str, optional
        What the lanes are built for on this machine
        (:func:`prescribed.sim.backends.lanes.lane_target`), recorded as ``lanes``
        and not compared by :func:`changed`: a sweep resumed, or a chunk run, on
        another CPU computes each run with that CPU's vector math.

    Returns
    -------
    dict
        ``prescribed``, ``numba``, ``numpy``, ``python``, ``backend`` and ``prescribed
        sources`` (a hash of the package's files), then one entry per user source file
        and data file (its name, relative to a root where possible → SHA-256, 16 hex
        digits).
    """
    import numba
    import numpy

    from ._jit import source_digest

    roots = list(roots)
    out = {
        "prescribed": package_version(),
        "numba": numba.__version__,
        "numpy": numpy.__version__,
        "python": platform.python_version(),
    }
    if backend is not None:
        out["backend"] = str(backend)
    if lanes is not None:
        out["lanes"] = lanes
    out["prescribed sources"] = source_digest()
    for path in sorted({*block_files(blocks), *(Path(f).resolve() for f in files)}):
        out[_label(path, roots)] = file_digest(path)
    return out


def package_version() -> str:
    """The installed version of ``prescribed`` ("0+unknown" when it is not installed)."""
    from importlib import metadata

    try:
        return metadata.version("prescribed")
    except metadata.PackageNotFoundError:
        return "0+unknown"


def write_provenance(folder, record: dict) -> None:
    """Write ``record`` to ``folder/provenance.json`` (atomically)."""
    import json

    from .output.files import atomic_write_text

    atomic_write_text(Path(folder) / PROVENANCE_FILE, json.dumps(record, indent=2) + "\n")


#: The file every result folder records its provenance in.
PROVENANCE_FILE = "provenance.json"


#: Entries of a provenance record that describe the machine, not the code: kept, not compared.
NOT_COMPARED = frozenset({"lanes"})


def changed(recorded: dict, now: dict) -> str | None:
    """The first difference between two :func:`provenance` records, as a phrase; None if equal.

    For example ``"my_laws.py changed"``, ``"numba changed (0.60.0 → 0.61.0)"``,
    ``"helpers/gains.py is reached now but was not"``.
    """
    versions = ("prescribed", "numba", "numpy", "python", "backend")
    for key in dict.fromkeys([*recorded, *now]):
        before, after = recorded.get(key), now.get(key)
        if before == after or key in NOT_COMPARED:
            continue
        if before is None:
            return f"{key} is reached now but was not"
        if after is None:
            return f"{key} is no longer reached"
        if after == "missing":
            return f"{key} is missing"
        if key in versions:
            return f"{key} changed ({before} → {after})"
        return f"{key} changed"
    return None


__all__ = [
    "PROVENANCE_FILE",
    "block_files",
    "block_modules",
    "changed",
    "closure_digest",
    "file_digest",
    "module_files",
    "package_version",
    "provenance",
    "scenario_blocks",
    "scenario_files",
    "user_file",
    "user_modules",
    "write_provenance",
]
