"""Faults end cleanly: Ctrl-C, SIGKILL of the parent, bad or lost schedulers, two writers, bugs.

Each case runs ``afsmc-study run`` in a subprocess of its own session, as a user would, and
checks the exit code, the one line printed, that no traceback is printed and that no process
of the session outlives the study.
"""

from __future__ import annotations

import contextlib
import json
import multiprocessing
import os
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from store_layout import stored_runs

from afsmc_study.main import main
from study.run import backends, runner
from study.run.scheduler import SchedulerError, probe_scheduler

ROOT = Path(__file__).resolve().parents[1]

CONFIG = """
[study]
name = "faults"
seed = 2

[[controllers]]
name = "afsmc"

[[controllers]]
name = "lqr"

[simulation]
T = 2.0

[axes]
initial_angles = { q1 = [0.0, 0.1, 0.2, 0.3], q2 = [0.1, -0.1, 0.2] }
"""
TOTAL = 24


@pytest.fixture
def config(tmp_path: Path) -> Path:
    file = tmp_path / "faults.toml"
    file.write_text(CONFIG)
    return file


def command(config: Path, out: Path, *extra: str) -> list[str]:
    return [
        sys.executable,
        "-m",
        "afsmc_study",
        "run",
        str(config),
        "--out",
        str(out),
        "--no-report",
        "--no-progress",
        *extra,
    ]


def _default_sigint() -> None:
    # a shell without job control starts background commands with SIGINT ignored, and Python
    # keeps it so: restore the default, as in an interactive terminal
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start(args: list[str]) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        args,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=ROOT,
        start_new_session=True,
        preexec_fn=_default_sigint,
    )


def stored(out: Path) -> int:
    return stored_runs(out)


def wait_for(condition: Any, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out waiting"
        time.sleep(0.02)


def session_processes(sid: int) -> list[int]:
    """Live (non-zombie) processes of session ``sid``."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[3]) == sid and fields[0] != "Z":
            pids.append(int(entry.name))
    return pids


def children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(p) for p in path.read_text().split()] if path.exists() else []


@pytest.mark.slow
def test_ctrl_c_is_one_line_and_leaves_no_process(config: Path, tmp_path: Path) -> None:
    config.write_text(CONFIG.replace("T = 2.0", "T = 600.0"))  # still running when Ctrl-C comes
    out = tmp_path / "out"
    process = start(command(config, out, "--jobs", "2"))
    wait_for(lambda: stored(out) >= 2)
    os.killpg(process.pid, signal.SIGINT)  # what a terminal's Ctrl-C does
    try:
        _, err = process.communicate(timeout=30)
    except subprocess.TimeoutExpired:  # fail without leaving the process and its pipes behind
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        raise
    assert process.returncode == 130
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    done = stored(out)
    assert lines[0] == (
        f"afsmc-study run: interrupted after {done} of {TOTAL} runs; run the same command to resume"
    )
    wait_for(lambda: not session_processes(process.pid), timeout=5)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is False
    rerun = subprocess.run(
        command(config, out, "--jobs", "2"),
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=300,
        check=True,
    )
    assert f"({TOTAL - done} computed, {done} already stored)" in rerun.stdout


@pytest.mark.slow
def test_sigkill_of_the_parent_kills_the_workers(config: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    process = start(command(config, out, "--jobs", "2"))
    wait_for(lambda: len(children(process.pid)) >= 2)  # (the runs may be stored only at the end)
    workers = children(process.pid)
    assert len(workers) >= 2, workers
    os.kill(process.pid, signal.SIGKILL)
    process.communicate(timeout=30)
    started = time.monotonic()
    wait_for(lambda: not session_processes(process.pid), timeout=5)
    assert time.monotonic() - started < 5
    # and the folder is resumable: the lock died with the process
    again = subprocess.run(
        command(config, out, "--jobs", "1"),
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=300,
    )
    assert again.returncode == 0, again.stderr


@pytest.mark.slow
def test_second_writer_exits_at_once_and_first_finishes(config: Path, tmp_path: Path) -> None:
    config.write_text(CONFIG.replace("T = 2.0", "T = 600.0"))  # long enough to overlap
    out = tmp_path / "out"
    first = start(command(config, out, "--jobs", "1"))
    wait_for(lambda: stored(out) >= 1)
    began = time.monotonic()
    second = subprocess.run(
        command(config, out, "--jobs", "1"),
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=60,
    )
    took = time.monotonic() - began
    assert second.returncode == 2
    assert f"another afsmc-study run (pid {first.pid}) is writing to this folder" in second.stderr
    assert "Traceback" not in second.stderr
    assert first.poll() is None, "the first run should still be running"
    assert took < 15  # imports only: it did not wait for the lock or run anything
    out_text, err = first.communicate(timeout=300)
    assert first.returncode == 0, err
    assert f"{TOTAL} runs ({TOTAL} computed, 0 already stored)" in out_text
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True
    assert len(pd.read_parquet(out / "metrics.parquet")) == TOTAL


@pytest.fixture
def fake_servers() -> Iterator[dict[str, str]]:
    """A port answering like an HTTP server and a port that accepts and never answers."""
    servers, held = [], []

    def serve(reply: bytes | None) -> str:
        server = socket.create_server(("127.0.0.1", 0))
        servers.append(server)

        def accept() -> None:
            while True:
                try:
                    conn, _ = server.accept()
                except OSError:
                    return
                held.append(conn)
                if reply:
                    conn.sendall(reply)

        threading.Thread(target=accept, daemon=True).start()
        return f"tcp://127.0.0.1:{server.getsockname()[1]}"

    free = socket.create_server(("127.0.0.1", 0))
    closed = f"tcp://127.0.0.1:{free.getsockname()[1]}"
    free.close()
    http = serve(b"HTTP/1.0 200 OK\r\n\r\nhello")
    yield {
        "http": http,
        "silent": serve(None),
        "closed": closed,
        "tls-closed": closed.replace("tcp://", "tls://"),
        "tls-http": http.replace("tcp://", "tls://"),
    }
    for item in [*servers, *held]:
        item.close()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("kind", "words", "code"),
    [
        ("not-an-address", "expected a scheduler address tcp://HOST:PORT", 2),
        ("closed", "cannot connect", 1),
        ("tls-closed", "cannot connect", 1),
        ("tls-http", "no TLS settings for a client", 1),
        ("http", "what answers is not a Dask scheduler", 1),
        ("silent", "no Dask scheduler answered within 3 s", 1),
    ],
)
def test_bad_scheduler_is_a_clear_error_within_10_s(
    config: Path,
    tmp_path: Path,
    fake_servers: dict[str, str],
    kind: str,
    words: str,
    code: int,
    capsys: pytest.CaptureFixture[str],
) -> None:
    address = fake_servers.get(kind, kind)
    out = tmp_path / "out"
    began = time.monotonic()
    assert (
        main(
            [
                "run",
                str(config),
                "--out",
                str(out),
                "--scheduler",
                address,
                "--no-report",
                "--no-progress",
            ]
        )
        == code
    )
    assert time.monotonic() - began < 10
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert words in err[0]
    assert not out.exists()  # no folder left behind before the first result


@pytest.mark.parametrize("host", ["127.0.0.1", "[::1]"])
def test_a_tls_address_to_a_closed_port_cannot_be_reached(host: str) -> None:
    family = socket.AF_INET6 if host.startswith("[") else socket.AF_INET
    try:
        free = socket.create_server((host.strip("[]"), 0), family=family)
    except OSError:
        pytest.skip(f"no loopback address {host} on this machine")
    address = f"tls://{host}:{free.getsockname()[1]}"
    free.close()
    with pytest.raises(SchedulerError) as refused:
        probe_scheduler(address)
    assert str(refused.value).startswith(f"--scheduler {address}: cannot connect (")
    assert "Connect call failed" in str(refused.value)  # the cause
    assert refused.value.exit_code == 1  # as for a tcp:// address nothing listens at


@pytest.mark.slow
def test_lost_scheduler_mid_run(config: Path, tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with socket.create_server(("127.0.0.1", 0)) as probe:
        port = probe.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    scheduler = subprocess.Popen(
        [*dask, "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
        start_new_session=True,
    )
    worker = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "distributed.cli.dask_worker",
            address,
            "--nthreads",
            "1",
            "--no-dashboard",
            "--no-nanny",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
        start_new_session=True,
    )
    # long runs: results reach the folder by chunk (a few seconds' worth, or the whole study if
    # it is shorter), so the scheduler must still be needed once two runs are stored
    config.write_text(CONFIG.replace("T = 2.0", "T = 600.0"))
    try:
        out = tmp_path / "out"
        wait_for(lambda: _answers(address), timeout=60)
        study = start(command(config, out, "--scheduler", address))
        wait_for(lambda: stored(out) >= 2)
        scheduler.kill()
        _, err = study.communicate(timeout=60)
        assert study.returncode == 1
        lines = err.strip().splitlines()
        assert len(lines) == 1, err
        done = stored(out)
        assert f"lost the scheduler after {done} runs" in lines[0]
        assert lines[0].endswith("rerun to resume")
        wait_for(lambda: not session_processes(study.pid), timeout=5)
    finally:
        for process in (scheduler, worker):
            process.kill()
            process.wait(timeout=30)


def _answers(address: str) -> bool:
    from study.run.scheduler import SchedulerError, probe_scheduler

    try:
        probe_scheduler(address, timeout=1.0)
    except SchedulerError:
        return False
    return True


def test_a_bug_is_internal_with_a_log(
    config: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    def broken(*args: Any, **kwargs: Any) -> Any:
        raise KeyError("a bug in the code")

    monkeypatch.setattr(runner, "run_fingerprints", broken)
    out = tmp_path / "out"
    assert main(["run", str(config), "--out", str(out), "--no-report", "--no-progress"]) == 3
    err = capsys.readouterr().err.strip()
    assert err.startswith("afsmc-study run: internal error (a bug, not bad input): KeyError")
    assert err.endswith(f"traceback in {out / 'error.log'}")
    assert "bad input" not in err.replace("not bad input", "")
    log = (out / "error.log").read_text()
    assert "Traceback" in log
    assert "a bug in the code" in log


NUMBA_INTERRUPT = '''
"""afsmc-study with a controller whose run is interrupted by Ctrl-C inside "numba"."""

import os
import signal
import sys
import time

from afsmc import registry
from afsmc.adaptive import AdaptiveFuzzySlidingMode, make_afsmc

CALLS = {"n": 0}
AT = 4  # the warm-up's simulation, two runs, then Ctrl-C in the third


class Interrupted(AdaptiveFuzzySlidingMode):
    def initial_state(self, x0):
        CALLS["n"] += 1
        if CALLS["n"] == AT:
            try:
                os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C, as a terminal sends it
                time.sleep(30)
            except KeyboardInterrupt as exc:  # what numba makes of it
                raise SystemError(
                    "CPUDispatcher(<function afsmc_kernel>) returned a result with an "
                    "exception set"
                ) from exc
        return super().initial_state(x0)


def make(**overrides):
    controller = make_afsmc(**overrides)
    controller.__class__ = Interrupted
    return controller


registry.register_controller("interrupted", make)
sys.argv = ["afsmc-study", *sys.argv[1:]]
from afsmc_study.main import console  # noqa: E402

console()
'''

INTERRUPT_CONFIG = """
[study]
name = "interrupt"
seed = 2

[[controllers]]
name = "interrupted"

[simulation]
T = 0.2

[axes]
initial_angles = { q1 = [0.0, 0.1, 0.2, 0.3], q2 = [0.1] }
"""


def _run_to_end(process: subprocess.Popen[str]) -> str:
    try:
        _, err = process.communicate(timeout=60)
    except subprocess.TimeoutExpired:  # fail without leaving the process and its pipes behind
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        raise
    return err


@pytest.mark.slow
def test_ctrl_c_that_numba_turns_into_an_error_is_no_failed_run(tmp_path: Path) -> None:
    script = tmp_path / "interrupting.py"
    script.write_text(NUMBA_INTERRUPT)
    config = tmp_path / "interrupt.toml"
    config.write_text(INTERRUPT_CONFIG)
    out = tmp_path / "out"
    args = [sys.executable, str(script), *command(config, out, "--jobs", "1")[3:]]
    process = start(args)
    err = _run_to_end(process)
    assert process.returncode == 130, err
    lines = err.strip().splitlines()
    assert lines == [
        "afsmc-study run: interrupted after 2 of 4 runs; run the same command to resume"
    ], err
    rows = pd.concat([pd.read_parquet(file) for file in (out / "runs").glob("*.parquet")])
    assert len(rows) == 2
    assert rows["success"].all()
    assert not rows["message"].astype(str).str.contains("SystemError").any()
    assert json.loads((out / "manifest.json").read_text())["complete"] is False
    rerun = start(args)  # resumes: this time the runs left come before the fourth call
    out_text, err = rerun.communicate(timeout=120)
    assert rerun.returncode == 0, err
    assert "(2 computed, 2 already stored)" in out_text
    assert json.loads((out / "manifest.json").read_text())["complete"] is True


STARTUP_INTERRUPT = '''
"""afsmc-study, with Ctrl-C arriving while module {target} is being imported."""

import os
import signal
import sys


class CtrlC:
    def find_spec(self, name, path=None, target=None):
        if name == {target!r}:
            sys.meta_path.remove(self)
            os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C, as a terminal sends it
            for _ in range(10_000_000):  # the handler raises KeyboardInterrupt here
                pass
        return None


sys.meta_path.insert(0, CtrlC())
sys.argv = ["afsmc-study", *sys.argv[1:]]
from afsmc_study.main import console  # noqa: E402

console()
'''


@pytest.mark.parametrize("target", ["numba", "study.run.runner"])
def test_ctrl_c_during_start_up_is_one_line(config: Path, tmp_path: Path, target: str) -> None:
    script = tmp_path / "startup.py"
    script.write_text(STARTUP_INTERRUPT.format(target=target))
    out = tmp_path / "out"
    process = start([sys.executable, str(script), *command(config, out)[3:]])
    err = _run_to_end(process)
    assert process.returncode == 130, err
    assert err.strip().splitlines() == ["afsmc-study run: interrupted"], err
    assert not out.exists()


_FULL_DISK = {
    "run file": ("/runs/", 1),  # the first rows chunk (a few seconds of results)
    "series file": ("/timeseries/", 1),
    "metrics table": ("metrics.parquet", 1),
    "manifest": ("manifest.json", 1),
    "final manifest": ("manifest.json", 2),
}


@pytest.mark.parametrize(
    "target",
    [
        "run file",
        *(pytest.param(t, marks=pytest.mark.slow) for t in _FULL_DISK if t != "run file"),
    ],
)
def test_a_full_disk_ends_a_parallel_study_promptly(
    config: Path, tmp_path: Path, target: str
) -> None:
    pattern, first = _FULL_DISK[target]
    out = tmp_path / "out"
    helper = [str(ROOT / "tests" / "full_disk.py"), pattern, str(first)]
    process = start([sys.executable, *helper, *command(config, out, "--jobs", "2")[3:]])
    try:
        _, err = process.communicate(timeout=120)  # it once hung until killed at 300 s
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
    lines = err.strip().splitlines()
    assert process.returncode == 1, err
    assert len(lines) == 1, err  # the error, and nothing after it (no Errno 9)
    assert "no space left on device (errno 28)" in lines[0]
    assert str(out) in lines[0]
    assert pattern.strip("/") in lines[0]
    wait_for(lambda: not session_processes(process.pid), timeout=10)  # no worker left


_POOL: list[ProcessPoolExecutor] = []  # the pool a forked worker reaches (it inherits this)


def _send_half_a_result(flag: str) -> None:
    """In a worker: begin a 1 MiB message on the pool's result pipe, and never finish it."""
    writer = _POOL[0]._result_queue._writer  # type: ignore[attr-defined]
    os.write(writer.fileno(), struct.pack("!i", 2**20) + b"x" * 16)
    Path(flag).touch()
    time.sleep(600)


def test_an_abandoned_pool_leaves_no_thread_for_the_interpreter_to_join(tmp_path: Path) -> None:
    # a worker terminated in the middle of sending a result once left the pool's manager
    # thread reading for ever, and the process hung at exit after printing its error
    context = multiprocessing.get_context("fork")
    pool = ProcessPoolExecutor(max_workers=1, mp_context=context)
    _POOL[:] = [pool]
    flag = tmp_path / "sent"
    writer = pool._result_queue._writer  # type: ignore[attr-defined]
    manager = None
    try:
        pool.submit(_send_half_a_result, str(flag))
        wait_for(flag.exists, timeout=60)
        manager = pool._executor_manager_thread  # type: ignore[attr-defined]
        assert manager is not None
        time.sleep(0.2)  # the manager is inside the message now
        backends._abandon(pool)
        assert not manager.is_alive()
    finally:
        _POOL.clear()
        writer.close()  # whatever happened, never leave pytest a thread to hang on
        if manager is not None:
            manager.join(timeout=10)
