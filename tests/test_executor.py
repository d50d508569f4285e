"""The executor: local processes and a real Dask cluster (a scheduler and two workers started
here on 127.0.0.1) give the same results as one process, for explore and verify --samples."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from test_explore import SMALL, write_spec


def _square_and_pid(x):
    return x * x, os.getpid()


def _cached(key):
    from mrr_toolkit.executor import worker_cache

    calls = []
    value = worker_cache(("test", key), lambda: calls.append(1) or (key, os.getpid()))
    return value, len(calls)


def test_map_keeps_the_order_and_completed_gives_every_index():
    from mrr_toolkit.executor import LocalExecutor

    with LocalExecutor(2) as ex:
        assert [r[0] for r in ex.map(_square_and_pid, range(20), in_flight=3)] == [
            x * x for x in range(20)]
        done = dict(ex.completed(_square_and_pid, iter(range(10)), in_flight=2))
        assert sorted(done) == list(range(10)) and all(done[k][0] == k * k for k in done)


def test_a_worker_prepares_once_per_key():
    from mrr_toolkit.executor import LocalExecutor

    with LocalExecutor(1) as ex:
        results = list(ex.map(_cached, ["a", "a", "b", "a"]))
    made = [n for _, n in results]
    assert made == [1, 0, 1, 0]  # "a" made once, reused after "b"
    assert results[0][0] == results[1][0] == results[3][0]


def test_bad_executor_options_are_one_line_errors():
    from mrr_toolkit.errors import ConfigError
    from mrr_toolkit.executor import open_executor

    with pytest.raises(ConfigError, match="--workers"):
        open_executor(None, 0)
    with pytest.raises(ConfigError, match="no Dask scheduler answers"):
        open_executor("tcp://127.0.0.1:9", None).close()


@pytest.mark.parametrize("address", ["foo", "http://x:1", "tcp://", "tcp://[::1",
                                     "ucx://127.0.0.1:1", "tcp://host:port", "FILE:junk",
                                     "FILE:{\"no\": 1}"])
def test_scheduler_addresses_are_checked_before_any_connection(address, tmp_path):
    from mrr_toolkit.errors import ConfigError
    from mrr_toolkit.executor import open_executor

    if address.startswith("FILE:"):
        path = tmp_path / "scheduler.json"
        path.write_text(address[5:], encoding="utf-8")
        address = str(path)
    with pytest.raises(ConfigError, match="is not") as info:
        open_executor(address)
    assert "--scheduler" in str(info.value) and "\n" not in str(info.value)


def test_local_workers_are_capped_by_the_cores():
    from mrr_toolkit.errors import ConfigError
    from mrr_toolkit.executor import LocalExecutor, max_local_workers, open_executor

    for n in (max_local_workers() + 1, 10 ** 9, 10 ** 30):
        with pytest.raises(ConfigError, match="at most"):
            open_executor(None, n)
        with pytest.raises(ConfigError, match="at most"):
            LocalExecutor(n)


def _sleep_and_tell(path):
    Path(path).write_text(str(os.getpid()), encoding="ascii")
    time.sleep(120)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the kernel's parent-death "
                    "signal is Linux's")
@pytest.mark.parametrize("how", ["SIGKILL", "SIGTERM"])
def test_workers_end_with_the_command_that_started_them(tmp_path, how):
    """A command killed (a CI timeout, ``kill PID``) leaves no worker process behind."""
    import signal

    pid_file = tmp_path / "worker.pid"
    code = ("import sys, time; sys.path.insert(0, sys.argv[2]); import test_executor as t; "
            "from mrr_toolkit.executor import LocalExecutor; ex = LocalExecutor(1); "
            "f = ex.submit(t._sleep_and_tell, sys.argv[1]); print('ready', flush=True); "
            "time.sleep(120)")
    parent = subprocess.Popen([sys.executable, "-c", code, str(pid_file),
                               str(Path(__file__).parent)], stdout=subprocess.PIPE, text=True)
    try:
        assert parent.stdout.readline().strip() == "ready"
        for _ in range(300):
            if pid_file.exists() and pid_file.read_text():
                break
            time.sleep(0.05)
        worker = int(pid_file.read_text())
        parent.send_signal(getattr(signal, how))
        parent.wait(timeout=30)
        for _ in range(200):
            try:
                os.kill(worker, 0)
            except ProcessLookupError:
                break
            with open(f"/proc/{worker}/stat", encoding="ascii") as fh:
                if fh.read().split(")")[-1].split()[0] == "Z":
                    break  # ended, not yet reaped
            time.sleep(0.05)
        else:
            os.kill(worker, signal.SIGKILL)
            pytest.fail(f"the worker {worker} outlived its parent")
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """A Dask scheduler and one worker process of two single-threaded workers on 127.0.0.1,
    started as the user would (``dask scheduler`` / ``dask worker``), stopped at the end."""
    exe = Path(sys.executable).with_name("dask")
    if not exe.exists():
        exe = shutil.which("dask")
    if exe is None:
        pytest.fail("the dask command is not installed beside the test interpreter")
    folder = tmp_path_factory.mktemp("dask")
    sched_file = folder / "scheduler.json"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    common = ["--no-dashboard"]
    scheduler = subprocess.Popen(
        [str(exe), "scheduler", "--scheduler-file", str(sched_file), "--host", "127.0.0.1",
         "--port", "0", *common], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        env=env, start_new_session=True)
    procs = [scheduler]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert sched_file.exists(), "the scheduler did not start"
        worker = subprocess.Popen(
            [str(exe), "worker", "--scheduler-file", str(sched_file), "--nworkers", "2",
             "--nthreads", "1", "--host", "127.0.0.1", *common],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, cwd=folder,
            start_new_session=True)
        procs.append(worker)
        from distributed import Client

        with Client(scheduler_file=str(sched_file), timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        yield str(sched_file)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def test_dask_executor_runs_tasks_on_two_workers(dask_cluster):
    from mrr_toolkit.executor import open_executor

    import math

    with open_executor(dask_cluster) as ex:
        assert ex.kind == "dask" and ex.workers == 2
        out = list(ex.map(math.factorial, range(12), in_flight=3))
        pids = {ex.submit(os.getpid).result() for _ in range(4)}
    assert out == [math.factorial(x) for x in range(12)]
    assert os.getpid() not in pids


def test_explore_on_a_dask_cluster_gives_the_table_of_a_local_run(tmp_path, dask_cluster, cli):
    spec = write_spec(tmp_path, SMALL)
    local, remote = tmp_path / "local", tmp_path / "dask"
    assert cli(["explore", str(spec), "-o", str(local), "--workers", "1"]).code == 0
    run = cli(["explore", str(spec), "-o", str(remote), "--scheduler", dask_cluster])
    assert run.code == 0, run.err
    assert "2 workers" in run.out
    assert (local / "candidates.csv").read_bytes() == (remote / "candidates.csv").read_bytes()


def test_verify_samples_on_dask_equal_one_process(dask_cluster):
    from mrr_toolkit.executor import open_executor
    from mrr_toolkit.scenario import load_scenario
    from mrr_toolkit.verify import verify

    s = load_scenario(None, {"duration": 1.0})
    one, _, _ = verify(s, samples=3, workers=1)
    with open_executor(dask_cluster) as ex:
        many, _, _ = verify(s, samples=3, executor=ex)
    assert [j.as_dict() for j in one.joints] == [j.as_dict() for j in many.joints]
    assert one.reasons == many.reasons and one.status == many.status


def test_verify_cli_takes_a_scheduler(tmp_path, dask_cluster, cli):
    import json

    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert cli(["verify", "--duration", "1", "--samples", "2", "--json", str(a)]).code == 0
    run = cli(["verify", "--duration", "1", "--samples", "2", "--json", str(b),
               "--scheduler", dask_cluster])
    assert run.code == 0, run.err
    ja, jb = json.loads(a.read_text()), json.loads(b.read_text())
    assert ja["joints"] == jb["joints"] and ja["verdict"] == jb["verdict"] == "pass"


def test_report_takes_a_scheduler(tmp_path, dask_cluster, cli):
    import json

    a, b = tmp_path / "a", tmp_path / "b"
    assert cli(["report", "--duration", "1", "--samples", "2", "-o", str(a)]).code == 0
    run = cli(["report", "--duration", "1", "--samples", "2", "-o", str(b),
               "--scheduler", dask_cluster])
    assert run.code == 0, run.err
    ja = json.loads((a / "report.json").read_text())
    jb = json.loads((b / "report.json").read_text())
    assert ja["verify"]["joints"] == jb["verify"]["joints"] and jb["verify"]["samples"] == 2
