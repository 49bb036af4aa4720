"""The package's layers are a contract: a module imports only from its own layer or below.

model ← control ← export (the Python-to-C translator) ← output ← sim (and its C lanes, built
with the translator) ← scenario ← study ← reproduction ← (cli, bench, studio, testing,
the package root).
``reproduction``, the seed paper's study, is a client of the engine: no engine module
imports it.
``_jit``, ``_checks``, ``_compile``, ``_from_plant``, ``_messages``, ``errors``,
``provenance``, ``control.layout``, ``output.files``, ``output.text`` and the block protocol
(``blocks`` and its modules) are base utilities that import nothing of the package above
them. Lazy imports inside functions count too.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2] / "src" / "prescribed"
BASE = {
    "_jit",
    "_checks",
    "_compile",
    "_from_plant",
    "_messages",
    "errors",
    "provenance",
    "output.files",
    "output.text",
    "control.layout",
}
ORDER = [
    "base",
    "model",
    "control",
    "export",
    "output",
    "sim",
    "scenario",
    "study",
    "reproduction",
    "top",
]


BASE_PACKAGES = ("blocks",)


def _layer(module: str) -> str:
    if module in BASE or module.split(".")[0] in BASE_PACKAGES:
        return "base"
    head = module.split(".")[0]
    return head if head in ORDER else "top"


def _modules():
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield ".".join(parts), path


def _imports(module: str, path: Path):
    """Package-relative names of every prescribed module ``module`` imports."""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join([*base, *([node.module] if node.module else [])])
                names = (
                    [target]
                    if node.module
                    else [f"{target}.{a.name}".strip(".") for a in node.names]
                )
            elif node.module and node.module.startswith("prescribed"):
                target = node.module.removeprefix("prescribed").strip(".")
                names = [target]
            else:
                continue
            for name in names:
                if name:
                    yield name
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("prescribed."):
                    yield alias.name.removeprefix("prescribed.")


MODULES = list(_modules())


@pytest.mark.parametrize(("module", "path"), MODULES, ids=[m or "prescribed" for m, _ in MODULES])
def test_module_imports_only_its_layer_or_below(module, path):
    mine = ORDER.index(_layer(module)) if module else ORDER.index("top")
    for target in _imports(module, path):
        theirs = ORDER.index(_layer(target))
        assert theirs <= mine, (
            f"{module or 'prescribed'} ({ORDER[mine]}) imports {target} ({ORDER[theirs]})"
        )


def test_the_contract_sees_the_layers():
    layers = {_layer(m) for m, _ in MODULES}
    assert set(ORDER) <= layers


def test_the_block_protocol_is_a_base_layer_and_model_does_not_reach_into_control():
    blocks = [(m, p) for m, p in MODULES if m.split(".")[0] == "blocks"]
    assert {"blocks", "blocks.spec", "blocks.layout", "blocks.entry", "blocks.compile"} <= {
        m for m, _ in blocks
    }
    assert all(_layer(m) == "base" for m, _ in blocks)
    for module, path in blocks:
        assert all(_layer(t) == "base" for t in _imports(module, path)), module
    for module, path in MODULES:
        if module.split(".")[0] == "model":
            assert not [t for t in _imports(module, path) if t.split(".")[0] == "control"], module
