"""Sweeps on Dask (``--dask``): the same results as the local pool, a lost worker costs a retry,
an unreachable scheduler is one line and exit 2 within the timeout.

Needs the optional extra ``exo-verify[dask]`` (in the ``test`` extra); skipped without it.
One 2-worker LocalCluster (processes, one thread each) serves the module.
"""

import json
import os
import signal
import socket
import sys
import threading
import time
from pathlib import Path

import pytest

from exo_verify.cli.main import main
from exo_verify.parallel import run_jobs

#: the module fixtures are computed once: every test of this module runs on one xdist worker
pytestmark = pytest.mark.xdist_group("dask")

ROOT = Path(__file__).resolve().parents[1]
DIC_GAINS = str(ROOT / "examples" / "gains" / "table1_dic.yaml")
MAP = ["map", "--controller", "dic", "--delta", "1", "--k3", "2", "--n", "2", "--no-progress"]
#: timing fields: they differ between runs, the numbers and verdicts must not
VOLATILE = {"seconds", "description", "rollout_seconds", "build_seconds"}


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed", reason="needs the optional extra exo-verify[dask]")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"}) as c, \
             distributed.Client(c, set_as_default=False) as client:
        yield c, client


def _strip(x):
    if isinstance(x, dict):
        return {k: _strip(v) for k, v in x.items() if k not in VOLATILE}
    if isinstance(x, list):
        return [_strip(v) for v in x]
    return x


def _run(argv, capsys):
    status = main(argv)
    out = capsys.readouterr()
    return status, out.out, out.err


@pytest.mark.slow
def test_map_on_dask_matches_the_local_pool(cluster, tmp_path, capsys):
    c, client = cluster
    client.wait_for_workers(2, timeout=30)
    local, dask = tmp_path / "local.json", tmp_path / "dask.json"
    assert _run(MAP + ["--out", str(tmp_path / "l.png"), "--json", str(local)], capsys)[0] == 0
    status, out, _ = _run(MAP + ["--out", str(tmp_path / "d.png"), "--json", str(dask), "--dask", c.scheduler_address],
                          capsys)
    assert status == 0
    a, b = json.loads(local.read_text()), json.loads(dask.read_text())
    assert _strip(a) == _strip(b)
    assert "proven (gf6)" in a["counts"] and "not certified" in a["counts"]   # a sweep with both verdicts


def _monte_carlo(capsys, *extra):
    status, out, _ = _run(["simulate", "--controller", "dic", "--gains", DIC_GAINS, "--monte-carlo", "3",
                           "--duration", "2", "--json", *extra], capsys)
    assert status == 0
    return json.loads(out)


@pytest.mark.slow
def test_monte_carlo_on_a_local_dask_cluster_matches_the_threads(cluster, capsys):
    local = _monte_carlo(capsys)
    dask = _monte_carlo(capsys, "--dask", "local")                 # starts (and closes) its own LocalCluster
    assert "jobs of up to" in dask["monte_carlo"][0]["description"]
    assert _strip(local) == _strip(dask)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("listener", [False, True], ids=["nothing-listens", "not-a-scheduler"])
def test_unreachable_scheduler_is_one_line_exit_2_nothing_written(cluster, tmp_path, capsys, listener):
    with socket.socket() as server:          # a listener that never answers: not a Dask scheduler
        if listener:
            server.bind(("127.0.0.1", 0))
            server.listen()
        port = server.getsockname()[1] if listener else _free_port()
        t0 = time.perf_counter()
        status, out, err = _run(MAP + ["--out", str(tmp_path / "m.png"), "--json", str(tmp_path / "m.json"),
                                       "--dask", f"tcp://127.0.0.1:{port}", "--dask-timeout", "1"], capsys)
        took = time.perf_counter() - t0
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("exo-verify: error: --dask tcp://127.0.0.1:"), err
    assert "within 1 s" in lines[0]
    assert took < 10
    assert not out and list(tmp_path.iterdir()) == []


def test_dask_without_the_extra_is_an_input_error(tmp_path):
    """In a fresh interpreter where ``import distributed`` fails (as without the extra)."""
    import subprocess

    code = ("import sys; sys.modules['distributed'] = None; from exo_verify.cli.main import main; "
            f"sys.exit(main({MAP + ['--out', str(tmp_path / 'm.png'), '--dask', 'local']!r}))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "exo-verify[dask]" in proc.stderr
    assert list(tmp_path.iterdir()) == []


def _slow_square_job():
    """A job that records each start (file name: value-pid-ns) and sleeps; defined in a closure so
    that Dask ships it by value (the workers cannot import this test module)."""
    def slow_square(x, delay, logdir):
        import os
        import time
        from pathlib import Path

        Path(logdir, f"{x}-{os.getpid()}-{time.time_ns()}").touch()
        time.sleep(delay)
        return x * x
    return slow_square


def test_a_killed_worker_costs_its_jobs_a_retry_not_the_sweep(cluster, tmp_path):
    _, client = cluster
    client.wait_for_workers(2, timeout=30)
    pids = list(client.run(os.getpid).values())
    victim = pids[0]
    jobs = [(x, 1.0, str(tmp_path)) for x in range(6)]
    result, failure = {}, {}

    def sweep():
        try:
            result["values"] = run_jobs(_slow_square_job(), jobs, client.get_executor())
        except BaseException as exc:  # noqa: BLE001 -- reported by the assertion below
            failure["exc"] = exc

    thread = threading.Thread(target=sweep)
    thread.start()
    deadline = time.monotonic() + 30
    while not any(p.name.split("-")[1] == str(victim) for p in tmp_path.iterdir()):
        assert time.monotonic() < deadline, "no job started on the chosen worker"
        time.sleep(0.02)
    started = [int(p.name.split("-")[0]) for p in tmp_path.iterdir() if p.name.split("-")[1] == str(victim)]
    os.kill(victim, signal.SIGKILL)                                   # mid-job: each job sleeps 1 s
    thread.join(60)
    assert not thread.is_alive() and not failure, failure
    assert result["values"] == [x * x for x in range(6)]
    starts = [int(p.name.split("-")[0]) for p in tmp_path.iterdir()]
    assert any(starts.count(x) >= 2 for x in started), "the killed worker's job was not re-run"


@pytest.mark.slow
def test_synthesis_on_dask_matches_the_local_pool(cluster, tmp_path, capsys):
    """Gain synthesis submits its jobs one at a time and takes them as they finish (JobQueue): on
    Dask's executor too, with the same choice, record and proven gains."""
    c, client = cluster
    client.wait_for_workers(2, timeout=30)
    argv = ["search", "--controller", "dic", "--delta", "1,4,1,1,1", "--joints", "1,2", "--family", "gf6",
            "--json", "--no-progress", "--no-bracket"]   # the bracket's jobs go through the same queue
    status, out_local, _ = _run(argv + ["--out", str(tmp_path / "l.yaml")], capsys)
    assert status == 0
    status, out_dask, _ = _run(argv + ["--out", str(tmp_path / "d.yaml"), "--dask", c.scheduler_address], capsys)
    assert status == 0
    a, b = json.loads(out_local), json.loads(out_dask)
    assert a.pop("files") != b.pop("files")
    assert _strip(a) == _strip(b) and all(r["verdict"] == "proven" for r in a["reports"])
    assert (tmp_path / "l.yaml").read_text().split("\n", 2)[2] == (tmp_path / "d.yaml").read_text().split("\n", 2)[2]
