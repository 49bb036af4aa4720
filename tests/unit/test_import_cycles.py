"""No import cycle anywhere in the package: the module graph (lazy imports included) is a DAG."""

from .test_layers import MODULES, _imports

NAMES = {module for module, _ in MODULES}


def _module_of(name: str) -> str:
    """The package module that an imported dotted name lives in ('' when none does)."""
    parts = name.split(".")
    while parts and ".".join(parts) not in NAMES:
        parts.pop()
    return ".".join(parts)


def _graph() -> dict[str, set[str]]:
    return {
        module: {_module_of(t) for t in _imports(module, path)} - {module, ""}
        for module, path in MODULES
    }


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_module_of_the_package_takes_part_in_an_import_cycle():
    assert _cycles(_graph()) == []
