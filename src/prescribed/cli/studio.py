"""``prescribed studio``: a local page to tune a law in the browser."""

from __future__ import annotations

import sys
from pathlib import Path

from .common import EXIT_OK, InputError


def studio(args) -> int:
    from ..studio import missing_requirements

    missing = missing_requirements()
    if missing:
        raise InputError(
            f"studio: needs the optional extra ({', '.join(missing)} missing): "
            'pip install -e ".[studio]"'
        )
    from ..scenario.schema import ScenarioError
    from ..studio import server
    from ..studio.runs import prepare

    if not 0 <= args.port <= 65535:
        raise InputError(f"--port: must be in [0, 65535], got {args.port}")
    try:
        served, initial = server.served_files(args.scenario)
        prepare({"base": {"scenario": initial}}, served)
    except ScenarioError as exc:
        raise InputError(f"{args.scenario}: {exc}") from None
    if not server.is_loopback(args.host):
        print(
            f"prescribed studio: warning: --host {args.host} is not a loopback address; "
            "anyone who can reach it and sees the token (sent unencrypted) can run simulations "
            "here",
            file=sys.stderr,
        )
    try:
        sock = server.bind(args.host, args.port)
    except OSError as exc:
        raise InputError(
            f"--host {args.host} --port {args.port}: cannot listen: {exc.strerror or exc}"
        ) from None
    folder = Path(args.scenario).resolve().parent if args.scenario else Path.cwd()
    server.serve(served, initial, sock, folder)
    return EXIT_OK
