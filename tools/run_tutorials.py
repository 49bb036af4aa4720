"""Run the tutorials in docs/tutorials/ as a reader would, and refresh their figures and output.

A tutorial is a Markdown page. Its fenced blocks are run in order, in one Python
namespace per page, in a fresh working folder, with ``MPLBACKEND=Agg``:

- a ``python`` block is executed in the page's namespace;
- a ``bash`` block is run by ``bash -e -o pipefail`` in the same folder, where
  ``prescribed`` is this interpreter's ``python -m prescribed``;
- a block of any language whose first line is ``# file: NAME`` is written to
  ``NAME`` in the working folder (a scenario, a sweep, a law module);
- a block right after a line ``<!-- not run -->`` is only shown;
- a ``text`` block right after a line ``<!-- output -->`` shows what the block
  before it printed; this tool rewrites it, the test does not compare it.

Figures the page shows as ``![...](figures/NAME.png)`` must be written by its
code into ``figures/`` of the working folder. ``tests/integration/test_tutorials.py``
runs every page this way and checks its outcome; this tool does the same and
then copies the figures into ``docs/tutorials/figures/`` and the output into the
page (``docs/make_docs.sh`` calls it)::

    python tools/run_tutorials.py                   # every page
    python tools/run_tutorials.py docs/tutorials/01-reproduce.md
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TUTORIALS = ROOT / "docs" / "tutorials"

_FENCE = re.compile(r"^```(\S*)\s*$")
_FILE = re.compile(r"^#\s*file:\s*(\S+)\s*$")
_FIGURE = re.compile(r"!\[[^\]]*\]\((figures/[^)\s]+)\)")
_NOT_RUN = "<!-- not run -->"
_OUTPUT = "<!-- output -->"


class TutorialError(RuntimeError):
    """A block of a tutorial failed; the message names the page and the line."""


@dataclass(frozen=True)
class Block:
    """One fenced block: its language, text, and the page lines it spans (1-based, inclusive)."""

    language: str
    code: str
    first: int  # line of the first code line
    last: int  # line of the last code line
    role: str  # "python", "bash", "file", "output" or "shown"
    file: str | None = None


def blocks(page: Path) -> list[Block]:
    """The fenced blocks of ``page``, in order, with what the runner does with each."""
    lines = page.read_text(encoding="utf-8").splitlines()
    found = []
    i = 0
    while i < len(lines):
        match = _FENCE.match(lines[i])
        if not match:
            i += 1
            continue
        language = match.group(1)
        end = i + 1
        while end < len(lines) and lines[end].rstrip() != "```":
            end += 1
        if end == len(lines):
            raise TutorialError(f"{page}:{i + 1}: a code block is not closed")
        code = "\n".join(lines[i + 1 : end]) + "\n"
        before = next((lines[j].strip() for j in range(i - 1, -1, -1) if lines[j].strip()), "")
        first_line = lines[i + 1] if end > i + 1 else ""
        named = _FILE.match(first_line)
        if before == _OUTPUT:
            role = "output"
        elif before == _NOT_RUN:
            role = "shown"
        elif named:
            role = "file"
        elif language in ("python", "bash"):
            role = language
        else:
            role = "shown"
        found.append(Block(language, code, i + 2, end, role, named.group(1) if named else None))
        i = end + 1
    return found


def figures(page: Path) -> list[str]:
    """The figures ``page`` shows from its own ``figures/`` folder."""
    return _FIGURE.findall(page.read_text(encoding="utf-8"))


def _bash(block: Block, page: Path, workdir: Path) -> str:
    import prescribed

    package_root = str(Path(prescribed.__file__).resolve().parents[1])
    env = dict(os.environ, MPLBACKEND="Agg", PRESCRIBED_PYTHON=sys.executable)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
    prelude = 'prescribed() { "$PRESCRIBED_PYTHON" -m prescribed "$@"; }\n'
    done = subprocess.run(
        ["bash", "-e", "-o", "pipefail", "-c", prelude + block.code],
        cwd=workdir,
        env=env,
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        raise TutorialError(
            f"{page}:{block.first}: the bash block exited {done.returncode}\n"
            f"{done.stdout}{done.stderr}"
        )
    return done.stdout


class _Tee(io.TextIOBase):
    def __init__(self, *streams):
        self.streams = streams

    def write(self, text):
        for stream in self.streams:
            stream.write(text)
        return len(text)

    def flush(self):
        for stream in self.streams:
            stream.flush()


def run_page(page: Path, workdir: Path, echo: bool = True) -> tuple[dict, dict[int, str]]:
    """Run every block of ``page`` in ``workdir``; return its namespace and, for each output
    block (by its first line), what the block before it printed."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    page = Path(page).resolve()
    workdir = Path(workdir).resolve()
    (workdir / "figures").mkdir(parents=True, exist_ok=True)
    namespace: dict = {"__name__": "__main__", "__file__": str(workdir / f"{page.stem}.py")}
    outputs: dict[int, str] = {}
    printed = ""
    old_cwd, old_env = os.getcwd(), os.environ.get("MPLBACKEND")
    known = set(sys.modules)
    os.environ["MPLBACKEND"] = "Agg"
    os.chdir(workdir)
    sys.path.insert(0, str(workdir))
    try:
        for block in blocks(page):
            if block.role == "file":
                (workdir / str(block.file)).write_text(block.code, encoding="utf-8")
                printed = ""
            elif block.role == "output":
                outputs[block.first] = printed
            elif block.role == "bash":
                printed = _bash(block, page, workdir)
                if echo:
                    sys.stdout.write(printed)
            elif block.role == "python":
                code = compile("\n" * (block.first - 1) + block.code, str(page), "exec")
                buffer = io.StringIO()
                streams = (buffer, sys.stdout) if echo else (buffer,)
                with contextlib.redirect_stdout(_Tee(*streams)):
                    exec(code, namespace)
                printed = buffer.getvalue()
    finally:
        os.chdir(old_cwd)
        sys.path.remove(str(workdir))
        if old_env is None:
            os.environ.pop("MPLBACKEND", None)
        else:
            os.environ["MPLBACKEND"] = old_env
        for name in set(sys.modules) - known:  # the page's own modules, written into workdir
            file = getattr(sys.modules[name], "__file__", None) or ""
            if file.startswith(str(workdir)):
                del sys.modules[name]
        plt.close("all")
    missing = [f for f in figures(page) if not (workdir / f).is_file()]
    if missing:
        raise TutorialError(f"{page}: shows figures its code did not write: {missing}")
    return namespace, outputs


def _with_outputs(page: Path, outputs: dict[int, str]) -> str:
    lines = page.read_text(encoding="utf-8").splitlines()
    for block in sorted(
        (b for b in blocks(page) if b.role == "output"), key=lambda b: b.first, reverse=True
    ):
        text = outputs.get(block.first, "").rstrip("\n").splitlines() or [""]
        lines[block.first - 1 : block.last] = text
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pages", nargs="*", type=Path, help="default: docs/tutorials/*.md")
    args = parser.parse_args(argv)
    pages = args.pages or sorted(TUTORIALS.glob("*.md"))
    for page in pages:
        print(f"== {page}", flush=True)
        with tempfile.TemporaryDirectory(prefix="tutorial-") as tmp:
            _, outputs = run_page(page, Path(tmp))
            target = page.resolve().parent / "figures"
            target.mkdir(exist_ok=True)
            for name in figures(page):
                shutil.copy(Path(tmp) / name, target / Path(name).name)
        page.write_text(_with_outputs(page, outputs), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
