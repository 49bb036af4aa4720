"""Check that the built API reference shows each public name as the object it is.

Run after ``mkdocs build``: ``python tools/check_api_docs.py site/api/index.html``.
It fails (exit 1, one line per problem) unless every name in ``prescribed.__all__``

* has an entry of its own, headed ``id="prescribed.NAME"`` (the top-level path);
* renders as what it is at run time: a class as a class, a function as a function,
  a constant as an attribute whose heading shows no value (never ``NAME = …``), and no
  code block on the page assigns it (``PTObserver = with_observer(…``,
  ``CONTROLLERS = BUILTIN``);
* if it is a dataclass with fields, names at least one of them in its entry's tables.
"""

import dataclasses
import html
import inspect
import re
import sys

import prescribed

_HEADING = re.compile(r'<h([1-6]) id="([^"]+)"[^>]*>(.*?)</h\1>', re.S)
_KIND = re.compile(r'<div class="doc doc-object doc-(\w+)">')
_CELL = re.compile(r'<tr class="doc-section-item">\s*<td>(.*?)</td>', re.S)
_CODE_BLOCK = re.compile(r"<pre[^>]*>(.*?)</pre>", re.S)


def _text(fragment: str) -> str:
    return html.unescape(re.sub(r"<[^>]+>", "", fragment))


def _kind(value) -> str:
    if inspect.isclass(value):
        return "class"
    return "function" if inspect.isfunction(value) else "attribute"


def _entry(page: str, headings: list[re.Match], heading: re.Match) -> str:
    """The HTML of an entry: to the next heading of its level or above (members are below)."""
    after = (h for h in headings if h.start() > heading.start() and h.group(1) <= heading.group(1))
    end = next(after, None)
    return page[heading.end() : end.start() if end else len(page)]


def problems(page: str) -> list[str]:
    """What is wrong with the API reference ``page`` (its HTML), one line each."""
    public = prescribed.__all__
    headings = list(_HEADING.finditer(page))
    found = []
    for name in public:
        value, kind = getattr(prescribed, name), _kind(getattr(prescribed, name))
        heading = next((h for h in headings if h.group(2) == f"prescribed.{name}"), None)
        if heading is None:
            found.append(f"{name}: no entry (a heading with id prescribed.{name})")
            continue
        shown = (_KIND.findall(page, 0, heading.start()) or ["nothing"])[-1]
        if shown != kind:
            found.append(f"{name}: renders as {shown}, is a {kind}")
        title = " ".join(_text(heading.group(3)).split())
        if kind != "function" and "=" in title:
            found.append(f"{name}: heading shows an assignment: {title}")
        if kind == "class" and dataclasses.is_dataclass(value):
            fields = {f.name for f in dataclasses.fields(value) if f.init}
            listed = {_text(c).strip() for c in _CELL.findall(_entry(page, headings, heading))}
            if fields and not fields & listed:
                found.append(f"{name}: a dataclass whose entry lists none of its fields")
    assigned = re.compile(
        rf"^\s*({'|'.join(public)})\b\s*(:[^=\n]*)?=(?!=)|= with_observer\(", re.M
    )
    for block in map(_text, _CODE_BLOCK.findall(page)):
        if match := assigned.search(block):
            line = block[match.start() :].strip().splitlines()[0]
            found.append(f"a code block shows an assignment, not the object: {line}")
    return found


def main(path: str) -> int:
    with open(path, encoding="utf-8") as handle:
        found = problems(handle.read())
    for problem in found:
        print(f"{path}: {problem}", file=sys.stderr)
    if found:
        return 1
    print(f"{path}: every one of the {len(prescribed.__all__)} public names has an entry as itself")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "site/api/index.html"))
