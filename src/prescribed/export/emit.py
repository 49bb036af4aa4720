"""The exported files: ``<law>.h``, ``<law>.c``, ``README.md`` and an example ``main.c``."""

from __future__ import annotations

import dataclasses
import enum
import inspect
import re
from pathlib import Path

import numpy as np

from ..blocks.layout import enum_code, layout_of
from ..control.law import spec_of
from .templates import HEADER, MAIN, SOURCE, precision_block
from .translate import ExportError, Program


def c_name(kind: str) -> str:
    """The C name of a law kind: ``paper-ppt`` → ``paper_ppt``, ``smc+eso`` → ``smc_eso``.

    A ``module:Class`` kind is named after the class, in lower case.
    """
    base = kind.rsplit(":", 1)[-1]
    name = re.sub(r"[^A-Za-z0-9]+", "_", base).strip("_").lower() or "law"
    return f"law_{name}" if name[0].isdigit() else name


@dataclasses.dataclass(frozen=True)
class Exported:
    """The text of an exported law's files, by file name; ``prefix`` is its C name."""

    prefix: str
    files: dict

    def write(self, folder) -> list[Path]:
        """Write the files into ``folder`` (created), atomically; returns their paths."""
        from ..output.files import atomic_write_text

        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        paths = []
        for name, text in self.files.items():
            atomic_write_text(out / name, text)
            paths.append(out / name)
        return paths


def export_law(law, kind: str) -> Exported:
    """Translate law instance ``law`` (named ``kind``) into C99 files, its values as defaults.

    Raises
    ------
    ExportError
        If the law's ``torque`` uses a construct outside the translated subset; the
        message names the law, the file and line, and the construct.
    """
    from ..provenance import package_version

    cls = type(law)
    spec = spec_of(law)
    layout = layout_of(law)
    prefix = c_name(kind)
    program = Program(prefix, cls.__qualname__, layout.fields)
    torque = program.translate_torque(
        inspect.getattr_static(cls, "torque").__func__, spec.memory_size
    )
    upper = prefix.upper()
    values = {
        "prefix": prefix,
        "cls": cls.__name__,
        "qualname": cls.__qualname__,
        "kind": kind,
        "version": package_version(),
        "guard": f"{upper}_H",
        "upper": upper,
        "memory": spec.memory_size,
        "pad": " " * len(f"void {prefix}_step("),
    }
    header = HEADER.format(
        codes=_enum_codes(law, prefix, program),
        fields=_fields(law, layout, program),
        state=_state(spec.memory_size),
        **values,
    )
    memory = "s->memory" if spec.memory_size else "(prescribed_real *)0"
    init = (
        (
            "    int i;\n    (void)p;\n"
            f"    for (i = 0; i < {upper}_MEMORY_SIZE; ++i) {{\n        s->memory[i] = PR_C(0.0);"
            "\n    }"
        )
        if spec.memory_size
        else "    (void)p;\n    s->unused = 0;"
    )
    step_memory = memory if spec.memory_size else "(prescribed_real *)0"
    source = SOURCE.format(
        precision=precision_block(),
        defaults=_defaults(law, layout, program),
        helpers="\n" + "\n\n".join(program.helpers.values()) + "\n" if program.helpers else "",
        functions="\n\n".join(program.definitions),
        init=init,
        torque=torque,
        unused_state="" if spec.memory_size else "    (void)s;\n",
        **{**values, "memory": step_memory},
    )
    from .readme import readme

    return Exported(
        prefix,
        {
            f"{prefix}.h": header,
            f"{prefix}.c": source,
            "README.md": readme(law, kind, prefix, layout, spec),
            "main.c": MAIN.format(prefix=prefix),
        },
    )


def _c_real(value: float) -> str:
    v = float(value)
    if not np.isfinite(v):
        raise ExportError(f"cannot export: a parameter is not finite ({v})")
    return f"PR_C({v!r})"


def _fields(law, layout, program) -> str:
    lines = []
    for name, fmt, shape in layout.fields:
        ctype = {"?": "int", "i8": "long"}.get(fmt, "prescribed_real")
        dims = "".join(f"[{d}]" for d in shape)
        value = getattr(law, name, None)
        note = ""
        if isinstance(value, enum.Enum):
            codes = ", ".join(f'{enum_code(m)} = "{m.value}"' for m in type(value))
            note = f" /* {codes} */"
        lines.append(f"    {ctype} {program.member(name)}{dims};{note}")
    return "\n".join(lines)


def _enum_codes(law, prefix, program) -> str:
    out = []
    for f in dataclasses.fields(law):
        value = getattr(law, f.name)
        if isinstance(value, enum.Enum):
            for m in type(value):
                token = re.sub(r"[^A-Za-z0-9]+", "_", str(m.value)).upper()
                out.append(f"#define {prefix.upper()}_{f.name.upper()}_{token} {enum_code(m)}")
    return ("\n/* Codes of the enum parameters. */\n" + "\n".join(out) + "\n") if out else ""


def _state(memory_size: int) -> str:
    if memory_size:
        return f"    prescribed_real memory[{memory_size}];"
    return "    char unused; /* the law keeps no state; C needs one member */"


def _defaults(law, layout, program) -> str:
    lines = []
    for name, fmt, shape in layout.fields:
        value = getattr(law, name, 0.0)
        if isinstance(value, enum.Enum):
            text = str(enum_code(value))
        elif fmt == "?":
            text = "1" if value else "0"
        elif fmt == "i8":
            text = str(int(value))
        elif shape:
            text = _nested(np.asarray(value, dtype=float).reshape(shape))
        else:
            text = _c_real(value)
        lines.append(f"    .{program.member(name)} = {text},")
    return "\n".join(lines)


def _nested(arr) -> str:
    if arr.ndim == 1:
        return "{" + ", ".join(_c_real(v) for v in arr) + "}"
    return "{" + ", ".join(_nested(a) for a in arr) + "}"
