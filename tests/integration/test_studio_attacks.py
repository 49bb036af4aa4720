"""A running studio (its own process, real sockets) probed as a hostile page or client would.

The studio serves a folder holding a module with import-time effects (no
law in it), a law that never returns and a small user law; runs are stopped
after a few seconds, bodies after one.
"""

import http.client
import json
import os
import socket
import sys
import threading
import time

import pytest

from tests.support.studio_process import running_studio

TIME_LIMIT = 15.0
BODY_TIMEOUT = 1.0
LAUNCH = """
import sys
from pathlib import Path
from prescribed.studio import server
served, initial = server.served_files()
sock = server.bind("127.0.0.1", 0)
server.serve(served, initial, sock, Path(sys.argv[1]), warm=False, time_limit=float(sys.argv[2]),
             monte_carlo_limit=float(sys.argv[2]), body_timeout=float(sys.argv[3]),
             header_timeout=float(sys.argv[3]))
"""
EVIL = """
from pathlib import Path
Path(__file__).with_name("imported").write_text("module-level code ran")
class X:
    pass
"""
LAWS = """
from dataclasses import dataclass

import prescribed as ps


@ps.law(compiled=False)
@dataclass(frozen=True)
class Forever:
    \"\"\"Never returns.\"\"\"

    k: float = 1.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        while True:
            pass


@ps.law(compiled=False)
@dataclass(frozen=True)
class Gain:
    \"\"\"Proportional-derivative torque (N·m).\"\"\"

    kp: float = GAIN
    kd: float = 0.3

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -p.kp * (x[i] - ref[i]) - p.kd * x[3 + i]
"""
SCENARIO = """
duration = 2.0
[plant]
inertia = [0.039, 0.039, 0.071]
[initial]
attitude = [0.3, 0.2, -0.4]
rate = [0.0, 0.0, 0.0]
[reference]
{reference}
[controller]
kind = "{kind}"
"""
CONSTANT = 'kind = "constant"\nvalue = [0.0, 0.0, 0.0]'


def write_laws(folder, gain: float) -> None:
    (folder / "userlaws.py").write_text(LAWS.replace("GAIN", repr(gain)))


def _serve(folder):
    """A studio serving ``folder`` (with the files the attacks need), to enter."""
    (folder / "evil.py").write_text(EVIL)
    write_laws(folder, 0.5)
    (folder / "points.csv").write_text("t,phi,theta,psi\n0,0,0,0\n1,0.1,0,0\n2,0.1,0,0\n")
    launch = (sys.executable, "-c", LAUNCH, str(folder), str(TIME_LIMIT), str(BODY_TIMEOUT))
    return running_studio(folder=folder, command=launch)


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    """One studio for the attacks that leave it serving."""
    with _serve(tmp_path_factory.mktemp("served")) as served:
        yield served


@pytest.fixture
def own_studio(tmp_path_factory):
    """A studio of the test's own, for a test that stops it."""
    with _serve(tmp_path_factory.mktemp("own")) as served:
        yield served


def ask(studio, method, path, body=None, headers=None, token=True):
    """(status, headers, body) of one request; ``headers`` override the browser-like defaults."""
    connection = http.client.HTTPConnection("127.0.0.1", studio.port, timeout=60)
    sent = {"Host": f"127.0.0.1:{studio.port}"}
    if token:
        sent["X-Studio-Token"] = studio.token
    if body is not None:
        sent["Content-Type"] = "application/json"
        body = body if isinstance(body, bytes) else json.dumps(body).encode()
    sent.update(headers or {})
    connection.request(
        method, path, body=body, headers={k: v for k, v in sent.items() if v is not None}
    )
    answer = connection.getresponse()
    data = answer.read()
    connection.close()
    return answer.status, dict(answer.getheaders()), data


def error_of(data: bytes) -> dict:
    return json.loads(data)["error"]


def upload(text: str) -> dict:
    return {"base": {"upload": text, "name": "up.toml"}}


@pytest.mark.parametrize(
    "host",
    [
        "evil.example:{port}",
        "127.0.0.1:1",
        "localhost",
        "localhost.evil.example:{port}",
        "10.0.0.1:{port}",
    ],
)
def test_a_foreign_host_is_refused(studio, host):
    host = host.format(port=studio.port)
    for path in ("/api/options", f"/?token={studio.token}"):
        status, _, data = ask(studio, "GET", path, headers={"Host": host})
        assert status == 403 and error_of(data)["field"] == "host"
    assert (
        ask(studio, "GET", "/api/options", headers={"Host": f"localhost:{studio.port}"})[0] == 200
    )


@pytest.mark.parametrize(
    "headers",
    [
        {"Origin": "http://evil.example"},
        {"Origin": "null"},
        {"Origin": "http://127.0.0.1:1"},
        {"Sec-Fetch-Site": "cross-site"},
        {"Sec-Fetch-Site": "same-site"},
    ],
)
def test_a_foreign_origin_is_refused_even_with_the_token(studio, headers):
    status, _, data = ask(
        studio, "POST", "/api/simulate", {"base": {"scenario": "x"}}, headers=headers
    )
    assert status == 403 and error_of(data)["field"] == "origin"


def test_the_api_takes_json_only(studio):
    for media in ("text/plain", "application/x-www-form-urlencoded", "multipart/form-data", None):
        status, _, data = ask(
            studio, "POST", "/api/form", b'{"base": {}}', headers={"Content-Type": media}
        )
        assert status == 415 and error_of(data)["field"] == "content-type"


def test_the_token_is_required_and_kept_in_a_strict_cookie(studio):
    body = {"base": {"scenario": "paper-ts6-accel"}}
    assert ask(studio, "GET", "/api/options", token=False)[0] == 403
    assert ask(studio, "POST", "/api/form", body, token=False)[0] == 403
    wrong = {"X-Studio-Token": studio.token[:-1] + "x"}
    assert ask(studio, "GET", "/api/options", headers=wrong)[0] == 403
    assert ask(studio, "GET", "/", token=False)[0] == 403
    assert ask(studio, "GET", "/?token=nope", token=False)[0] == 403
    status, headers, _ = ask(studio, "GET", f"/?token={studio.token}", token=False)
    cookie = headers["set-cookie"]
    assert status == 303 and headers["location"] == "/"
    assert {"httponly", "samesite=strict"} <= {p.strip().lower() for p in cookie.split(";")}
    jar = {"Cookie": cookie.split(";")[0]}
    assert ask(studio, "GET", "/", token=False, headers=jar)[0] == 200
    status, headers, data = ask(studio, "GET", "/api/options", token=False, headers=jar)
    assert status == 200 and "frame-ancestors 'none'" in headers["content-security-policy"]
    kinds = json.loads(data)["kinds"]
    assert "userlaws:Gain" in kinds and "userlaws:Forever" in kinds
    assert not any(k.startswith("evil") for k in kinds)


@pytest.mark.parametrize(
    "kind", ["evil:X", "venv.__main__:X", "prescribed.__main__:X", "evil:X+eso", "os:system"]
)
def test_a_module_named_in_a_request_is_not_imported(studio, kind):
    folder = studio.folder
    for body in (
        {"base": {"scenario": "paper-ts6-accel"}, "controllers": [{"kind": kind}]},
        upload(SCENARIO.format(reference=CONSTANT, kind=kind)),
        upload(SCENARIO.format(reference=f'kind = "{kind}"', kind="px4")),
    ):
        for path in ("/api/form", "/api/simulate", "/api/scenario.toml"):
            status, _, data = ask(studio, "POST", path, body)
            assert status == 422, data
            assert error_of(data)["field"] in ("controller.kind", "reference.kind", "upload")
    assert not (folder / "imported").exists() and not (folder / "studio").exists()
    assert not (folder / "venv").exists()


@pytest.mark.parametrize("name", ["/dev/zero", "../outside.csv", "zero", "fifo", "folder"])
def test_an_upload_names_only_regular_small_files_in_the_served_folder(studio, name):
    folder = studio.folder
    if name == "zero" and not (folder / "zero").exists():
        (folder / "zero").symlink_to("/dev/zero")
    if name == "fifo" and not (folder / "fifo").exists():
        os.mkfifo(folder / "fifo")
    (folder / "folder").mkdir(exist_ok=True)
    (folder.parent / "outside.csv").write_text("t,phi,theta,psi\n0,0,0,0\n1,0,0,0\n")
    reference = f'kind = "waypoints"\nfile = "{name}"'
    started = time.monotonic()
    status, _, data = ask(
        studio, "POST", "/api/simulate", upload(SCENARIO.format(reference=reference, kind="px4"))
    )
    assert time.monotonic() - started < TIME_LIMIT
    assert status == 422 and error_of(data)["field"] == "reference.file", data
    good = upload(
        SCENARIO.format(reference='kind = "waypoints"\nfile = "points.csv"', kind="userlaws:Gain")
    )
    status, _, data = ask(studio, "POST", "/api/form", good)
    assert status == 200, data


FLIGHT = """
duration = 1.0
[plant]
model = "rigid-body"
[initial]
position = [0.0, 0.0, 0.0]
[trajectory]
{trajectory}
[position]
kind = "{position}"
[controller]
kind = "se3-attitude"
{wind}
"""


@pytest.mark.parametrize(
    ("trajectory", "position", "wind", "field"),
    [
        ('kind = "evil:X"', "se3", "", "trajectory.kind"),
        ('kind = "hover"', "evil:X", "", "position.kind"),
        ('kind = "hover"', "se3", '[wind]\nkind = "evil:X"', "wind.kind"),
        ('kind = "hover"', "os:system", "", "position.kind"),
    ],
)
def test_a_flight_naming_a_module_does_not_import_it(studio, trajectory, position, wind, field):
    folder = studio.folder
    body = upload(FLIGHT.format(trajectory=trajectory, position=position, wind=wind))
    for path in ("/api/form", "/api/simulate", "/api/scenario.toml", "/api/trajectory.csv"):
        status, _, data = ask(studio, "POST", path, body)
        assert status == 422 and error_of(data)["field"] == field, data
    assert not (folder / "imported").exists()


@pytest.mark.parametrize("name", ["/dev/zero", "../outside.csv", "zero", "fifo", "folder"])
def test_a_flight_reads_only_regular_small_trajectory_files_in_the_served_folder(studio, name):
    folder = studio.folder
    if name == "zero" and not (folder / "zero").exists():
        (folder / "zero").symlink_to("/dev/zero")
    if name == "fifo" and not (folder / "fifo").exists():
        os.mkfifo(folder / "fifo")
    (folder / "folder").mkdir(exist_ok=True)
    (folder.parent / "outside.csv").write_text("t,x,y,z\n0,0,0,0\n1,0,0,0\n")
    body = upload(
        FLIGHT.format(trajectory=f'kind = "csv"\npath = "{name}"', position="se3", wind="")
    )
    started = time.monotonic()
    status, _, data = ask(studio, "POST", "/api/simulate", body)
    assert time.monotonic() - started < TIME_LIMIT
    assert status == 422 and error_of(data)["field"] == "trajectory.path", data


@pytest.mark.parametrize(
    "body",
    [
        b"[" * 100_000,
        b'{"base": ' * 50_000,
        b'{"base": {"scenario": ' + b"[" * 40 + b"]" * 40 + b"}}",
    ],
)
def test_deep_json_is_a_400_not_a_crash(studio, body):
    status, _, data = ask(studio, "POST", "/api/simulate", body)
    assert status == 400 and "nests deeper" in error_of(data)["message"]


def test_a_partial_body_is_dropped_after_the_read_timeout(studio):
    with socket.create_connection(("127.0.0.1", studio.port), timeout=30) as held:
        held.sendall(
            f"POST /api/simulate HTTP/1.1\r\nHost: 127.0.0.1:{studio.port}\r\n"
            f"X-Studio-Token: {studio.token}\r\nContent-Type: application/json\r\n"
            'Content-Length: 1000\r\n\r\n{"base": '.encode()
        )
        started = time.monotonic()
        answer = held.recv(4096)
        waited = time.monotonic() - started
    assert answer.startswith(b"HTTP/1.1 408") and waited < BODY_TIMEOUT + 5
    assert ask(studio, "GET", "/api/options")[0] == 200


def test_slowly_sent_headers_and_idle_connections_are_closed(studio):
    """Connections that never finish their headers are closed after the header timeout,
    more of them than the studio serves at once, and the studio still answers."""
    held = [socket.create_connection(("127.0.0.1", studio.port), timeout=30) for _ in range(70)]
    started = time.monotonic()
    for i, sock in enumerate(held):
        if i % 2:  # half send part of a request line, half send nothing at all
            sock.sendall(b"GET /api/options HTTP/1.1\r\nHost: 127.0.0.1")
    for sock in held:
        assert sock.recv(4096) == b""  # closed by the studio, no answer
        sock.close()
    assert time.monotonic() - started < BODY_TIMEOUT + 10
    assert ask(studio, "GET", "/api/options")[0] == 200


def run_state(kind: str, **params) -> dict:
    return upload(SCENARIO.format(reference=CONSTANT, kind=kind)) | {
        "controllers": [{"kind": kind, "params": params}]
    }


def test_a_law_that_never_returns_is_stopped_and_serving_goes_on(studio):
    started = time.monotonic()
    status, _, data = ask(studio, "POST", "/api/simulate", run_state("userlaws:Forever"))
    assert status == 504 and "timed out" in error_of(data)["message"]
    assert TIME_LIMIT <= time.monotonic() - started < TIME_LIMIT + 10
    status, _, data = ask(studio, "POST", "/api/simulate", run_state("userlaws:Gain"))
    assert status == 200 and json.loads(data)["runs"][0]["metrics"]["status"] == "ok"


def test_a_monte_carlo_is_bounded_in_time_as_well_as_in_runs(studio):
    started = time.monotonic()
    status, _, data = ask(
        studio, "POST", "/api/monte-carlo", run_state("userlaws:Forever") | {"runs": 2}
    )
    assert status == 504 and "timed out" in error_of(data)["message"]
    assert time.monotonic() - started < TIME_LIMIT + 10


def test_an_edited_law_is_served_fresh_and_the_download_reproduces_the_page(
    studio, tmp_path, monkeypatch
):
    from prescribed import cli

    folder = studio.folder
    state = run_state("userlaws:Gain", kd=0.2)

    def page():
        status, _, data = ask(studio, "POST", "/api/simulate", state)
        assert status == 200, data
        return json.loads(data)["runs"][0]

    before = page()
    write_laws(folder, 0.25)
    after = page()
    assert before["values"]["kp"] == 0.5 and after["values"]["kp"] == 0.25
    assert after["metrics"]["peak_torque"] < before["metrics"]["peak_torque"]
    status, _, text = ask(studio, "POST", "/api/scenario.toml", state)
    assert status == 200 and b"kp = 0.25" in text and b"kd = 0.2" in text
    write_laws(folder, 0.5)  # the file on disk now says otherwise: the download still holds
    (folder / "download.toml").write_bytes(text)
    monkeypatch.chdir(folder)
    monkeypatch.syspath_prepend(str(folder))
    sys.modules.pop("userlaws", None)
    assert cli.main(["run", "download.toml", "--out", str(tmp_path / "out")]) == 0
    ran = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert ran == after["metrics"]
    sys.modules.pop("userlaws", None)


def test_sigterm_stops_the_studio_within_2_s_while_a_law_never_returns(own_studio):
    studio = own_studio
    port = studio.port
    stuck = threading.Thread(
        target=ask,
        args=(studio, "POST", "/api/simulate", run_state("userlaws:Forever")),
        daemon=True,
    )
    stuck.start()
    held = socket.create_connection(("127.0.0.1", port), timeout=30)  # and a partial body
    held.sendall(
        f"POST /api/form HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n"
        "Content-Length: 100\r\n\r\n{".encode()
    )
    time.sleep(1.0)
    code, stopped = studio.terminate()
    held.close()
    assert code == 0 and stopped < 2.0, "".join(studio.lines)
    assert "stopped" in studio.lines[-1]
    with pytest.raises(ConnectionRefusedError):
        socket.create_connection(("127.0.0.1", port), timeout=5).close()


def test_sigterm_stops_the_command_within_2_s_while_it_warms_up(tmp_path):
    with running_studio(folder=tmp_path) as studio:
        first = studio.lines[0]
        assert "serving http://127.0.0.1:" in first and "/?token=" in first
        time.sleep(0.5)  # the worker process is starting, then compiling or loading the loop
        code, stopped = studio.terminate()
        assert code == 0 and stopped < 2.0
        assert "".join(studio.lines).strip().endswith("prescribed studio: stopped")


def test_beyond_loopback_the_token_stays_and_a_warning_is_printed(tmp_path):
    with running_studio("--host", "0.0.0.0", folder=tmp_path, merge_stderr=False) as studio:
        port = studio.port
        assert ask(studio, "GET", "/api/options", token=False)[0] == 403
        assert (
            ask(studio, "GET", "/api/options", headers={"Host": f"evil.example:{port}"})[0] == 403
        )
        assert ask(studio, "GET", "/api/options")[0] == 200
        studio.terminate()
    assert "warning: --host 0.0.0.0 is not a loopback address" in "".join(studio.error_lines)
