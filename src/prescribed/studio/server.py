"""Start the studio: bind a socket, say where, serve until SIGINT or SIGTERM."""

from __future__ import annotations

import contextlib
import ipaddress
import signal
import socket
import threading
from pathlib import Path

from ..scenario.shipped import shipped_scenarios
from .documents import Base, read_base

FIRST_SCENARIO = "paper-ts6-accel"
#: Seconds a connection may take to send a request's headers (from its opening or from the
#: end of the previous answer) before it is closed; a slow sender cannot hold a connection.
HEADER_TIMEOUT = 10.0


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine only (127.0.0.0/8, ::1 or localhost)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def served_files(path=None) -> tuple[dict[str, Base], str]:
    """The files the page may choose (``path`` first, then the shipped scenarios, flights
    among them) and the first one's name."""
    served = {name: read_base(p) for name, p in shipped_scenarios().items()}
    first = served.pop(FIRST_SCENARIO)
    served = {FIRST_SCENARIO: first, **served}
    if path is None:
        return served, FIRST_SCENARIO
    base = read_base(path)
    name = (
        base.name if base.name.removesuffix(".toml") in served else base.name.removesuffix(".toml")
    )
    return {name: base, **served}, name


def bind(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host:port`` (port 0: a free one); raises OSError."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host.strip("[]"), port))
        sock.listen(64)
    except OSError:
        sock.close()
        raise
    return sock


def _server_class():
    import uvicorn

    class Server(uvicorn.Server):
        """uvicorn's server, except that SIGINT and SIGTERM end the command with exit code 0
        after the graceful shutdown (uvicorn re-raises the signal once it has stopped), and
        stop the app's simulations at once (``on_exit``)."""

        on_exit = None

        def handle_exit(self, sig, frame):
            super().handle_exit(sig, frame)
            if self.on_exit is not None:
                self.on_exit()

        @contextlib.contextmanager
        def capture_signals(self):
            if threading.current_thread() is not threading.main_thread():
                yield
                return
            stops = (signal.SIGINT, signal.SIGTERM)
            previous = {sig: signal.signal(sig, self.handle_exit) for sig in stops}
            try:
                yield
            finally:
                for sig, handler in previous.items():
                    signal.signal(sig, handler)

    return Server


def _protocol_class(header_timeout: float):
    """uvicorn's h11 protocol, closing a connection whose request headers are not all in
    within ``header_timeout`` seconds of its opening or of the previous answer."""
    import h11
    from uvicorn.protocols.http.h11_impl import H11Protocol

    class Protocol(H11Protocol):
        header_timer = None

        def _arm(self):
            if self.header_timer is not None:
                self.header_timer.cancel()
            self.header_timer = self.loop.call_later(header_timeout, self._headers_late)

        def _headers_late(self):
            self.header_timer = None
            if self.conn.their_state is h11.IDLE and not self.transport.is_closing():
                self.transport.close()

        def connection_made(self, transport):
            super().connection_made(transport)
            self._arm()

        def on_response_complete(self):
            super().on_response_complete()
            if not self.transport.is_closing():
                self._arm()

        def connection_lost(self, exc):
            if self.header_timer is not None:
                self.header_timer.cancel()
            super().connection_lost(exc)

    return Protocol


def serve(
    served: dict[str, Base],
    initial: str,
    sock: socket.socket,
    folder: Path | None = None,
    warm: bool = True,
    header_timeout: float = HEADER_TIMEOUT,
    **limits,
) -> None:
    """Serve the studio on the bound ``sock`` until SIGINT or SIGTERM (uvicorn's handlers).

    Prints the address with this launch's token first (open it to use the
    page); ``warm`` compiles the first scenario's law at once; a connection that has
    not sent a request's headers ``header_timeout`` seconds after it opened (or after
    the previous answer) is closed; ``limits`` go to
    :func:`~prescribed.studio.app.create_app` (``time_limit`` and the like).
    """
    import uvicorn

    from .app import create_app

    host, port = sock.getsockname()[:2]
    app = create_app(served, initial, folder, warm, bound=host, **limits)
    shown = f"[{host}]" if ":" in host else host
    if ipaddress.ip_address(host).is_unspecified:
        shown = "127.0.0.1" if ":" not in host else "[::1]"
    print(
        f"prescribed studio: serving http://{shown}:{port}/?token={app.token} (Ctrl-C stops it)",
        flush=True,
    )
    config = uvicorn.Config(
        app,
        http=_protocol_class(header_timeout),
        log_level="warning",
        lifespan="off",
        limit_concurrency=64,
        timeout_keep_alive=5,
        timeout_graceful_shutdown=1,
    )
    server = _server_class()(config)
    server.on_exit = app.close
    try:
        server.run(sockets=[sock])
    finally:
        app.close()
        sock.close()
    print("prescribed studio: stopped", flush=True)
