"""``prescribed export c``: a law as a self-contained C99 library."""

from __future__ import annotations

from pathlib import Path

from .common import EXIT_OK, InputError, claim, load, out_error


def _law(args):
    """The law to export: a scenario file's controller, or --controller KIND KEY=VALUE …."""
    from ..model.plant import Plant
    from ..scenario.laws import build_controller, options_table

    files = [i for i in args.inputs if "=" not in i]
    pairs = [i for i in args.inputs if "=" in i]
    if args.controller is None:
        if len(files) != 1 or pairs:
            raise InputError(
                "export c: give one SCENARIO.toml, or --controller KIND with KEY=VALUE options"
            )
        return load(files[0], args).controller
    if files:
        raise InputError(
            f"export c: {files[0]!r}: with --controller, give KEY=VALUE options "
            "only (or a scenario file without --controller)"
        )
    try:
        table = options_table(args.controller, pairs, [Path.cwd()])
    except ValueError as exc:
        raise InputError(f"export c: {exc}") from None
    try:
        return build_controller(table, Plant(), search=[Path.cwd()])
    except (TypeError, ValueError) as exc:  # ScenarioError is a ValueError
        raise InputError(f"--controller {args.controller}: {exc}") from None


def export(args) -> int:
    from ..control.registry import kind_of
    from ..export import ExportError, export_law

    law = _law(args)
    try:
        exported = export_law(law, kind_of(law))
    except ExportError as exc:
        raise InputError(str(exc)) from None
    with claim(args.out, "export", args.overwrite):
        try:
            paths = exported.write(args.out)
        except OSError as exc:
            raise out_error(args.out, exc) from None
    print(f"wrote {', '.join(str(p) for p in paths)}")
    return EXIT_OK
