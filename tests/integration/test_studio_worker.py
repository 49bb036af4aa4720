"""The studio's worker process, its catalogue of nameable laws and its JSON depth bound."""

import time

import pytest

from tests.requirements import require_extra_here

require_extra_here("studio", "starlette", "uvicorn")

from prescribed.studio import catalogue  # noqa: E402
from prescribed.studio.app import json_depth  # noqa: E402
from prescribed.studio.documents import PageError  # noqa: E402
from prescribed.studio.worker import StoppedError, Worker, _resident_bytes  # noqa: E402
from tests.requirements import have, require  # noqa: E402

STATE = {"base": {"scenario": "paper-ts6-accel"}}


def test_a_worker_past_its_memory_ceiling_or_of_older_sources_is_replaced(served):
    require(have("starlette"), "the studio extra is not installed")
    worker = Worker(served, None, max_bytes=1)
    try:
        form = worker.call("form", STATE, 300, generation="a")
        assert form["controllers"][0]["kind"] == "paper-ppt"
        assert worker.process is None  # over the ceiling: gone after its job
        worker.max_bytes = 1 << 40
        worker.call("form", STATE, 300, generation="a")
        first = worker.process.pid
        worker.call("form", STATE, 300, generation="a")
        assert worker.process.pid == first
        worker.call("form", STATE, 300, generation="b")  # the laws' sources changed
        assert worker.process.pid != first
        with pytest.raises(PageError) as info:
            worker.call("form", {"base": {"scenario": "nope"}}, 300, generation="b")
        assert info.value.field == "scenario"
    finally:
        worker.close()
    with pytest.raises(StoppedError):
        worker.call("form", STATE, 300)


def waypoints(count: int) -> dict:
    times = [2.0 * i / (count - 1) for i in range(count)]
    attitudes = [[0.1 * (i % 2), 0.0, 0.0] for i in range(count)]
    return {
        "base": {
            "name": "w.toml",
            "upload": f"""duration = 2.0
[plant]
inertia = [0.039, 0.039, 0.071]
[initial]
attitude = [0.3, 0.2, -0.4]
rate = [0.0, 0.0, 0.0]
[reference]
kind = "waypoints"
times = {times}
attitudes = {attitudes}
[controller]
kind = "px4"
""",
        }
    }


def test_repeated_shapes_stay_under_the_memory_ceiling(served):
    require(have("starlette"), "the studio extra is not installed")
    worker = Worker(served, None, max_bytes=1 << 40)
    try:
        worker.call("simulate", waypoints(3), 300)
        worker.max_bytes = _resident_bytes(worker.process.pid) + (6 << 20)
        for count in range(4, 10):  # each shape compiled anew (unless on disk already)
            out = worker.call("simulate", waypoints(count), 300)
            assert out["runs"][0]["metrics"]["status"] == "ok"
            if worker.process is not None:  # else replaced, having grown past the ceiling
                assert _resident_bytes(worker.process.pid) <= worker.max_bytes
    finally:
        worker.close()


def test_json_depth_skips_strings():
    assert json_depth(b'{"a": "[[[[{{{{", "b": [[1], {"c": "]]]"}]}') == 3
    assert json_depth(b'"\\"[[["') == 0
    assert json_depth(b"[" * 50 + b"]" * 50) == 50


def test_the_catalogue_reads_decorated_classes_without_importing(tmp_path, served):
    (tmp_path / "mine.py").write_text(
        "import prescribed as ps\nfrom prescribed import law, reference\n"
        "open('imported', 'w').close()\n"
        "@ps.law\nclass A: ...\n@law(memory_size=2)\nclass B: ...\n@reference\nclass R: ...\n"
        "class Plain: ...\ndef f():\n    @law\n    class Inner: ...\n"
    )
    (tmp_path / "broken.py").write_text("def (:\n")
    (tmp_path / "not-a-module.py").write_text("@law\nclass C: ...\n")
    found = catalogue.find([tmp_path], served)
    assert not (tmp_path / "imported").exists()
    assert {"mine:A", "mine:B"} <= found.laws and found.signals >= {"mine:R"}
    assert not {"mine:Plain", "mine:Inner", "mine:R", "not-a-module:C"} & found.laws
    assert found.offered[0] == "paper-ppt" and "none" not in found.offered
    for kind in ("mine:A+eso", "px4+ndo", "paper-ppt", 3):
        catalogue.check_law(kind, found)
    with pytest.raises(PageError) as info:
        catalogue.check_law("mine:Plain", found, 1)
    assert info.value.field == "controller.kind" and info.value.controller == 1
    before = catalogue.signature([tmp_path])
    (tmp_path / "mine.py").write_text("@law\nclass D: ...\n")
    assert catalogue.signature([tmp_path]) != before


def test_a_job_growing_past_the_hard_memory_limit_is_stopped(served, tmp_path):
    require(have("starlette"), "the studio extra is not installed")
    from prescribed.studio.worker import OverMemoryError

    (tmp_path / "hog.py").write_text(
        "from dataclasses import dataclass\nimport prescribed as ps\n"
        "@ps.law(compiled=False)\n@dataclass(frozen=True)\nclass Hog:\n"
        "    k: float = 1.0\n    @staticmethod\n    def torque(t, x, ref, p, memory, tau):\n"
        "        held = [b'x' * (64 << 20) for _ in range(8)]\n        while held:\n"
        "            pass\n"
    )
    state = waypoints(3)
    state["base"]["upload"] = state["base"]["upload"].replace('"px4"', '"hog:Hog"')
    worker = Worker(served, tmp_path)
    try:
        worker.call("form", state, 300)
        worker.hard_bytes = _resident_bytes(worker.process.pid) + (256 << 20)
        started = time.monotonic()
        with pytest.raises(OverMemoryError):
            worker.call("simulate", state, 300)
        assert time.monotonic() - started < 60 and worker.process is None
        assert worker.call("form", state, 300)["controllers"][0]["kind"] == "hog:Hog"
    finally:
        worker.close()


def test_the_worker_outlives_the_thread_that_started_it(served):
    """The worker dies with the studio's process (PR_SET_PDEATHSIG), not with the thread that
    happened to start it (the warm-up's, a thread pool's)."""
    import threading

    worker = Worker(served, None)
    try:
        starter = threading.Thread(target=worker.call, args=("form", STATE, 300))
        starter.start()
        starter.join()
        first = worker.process.pid
        time.sleep(0.5)  # a parent-death signal would have arrived by now
        assert worker.process.poll() is None
        worker.call("form", STATE, 300)
        assert worker.process.pid == first
    finally:
        worker.close()
