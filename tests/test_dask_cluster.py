"""A real Dask cluster: `dask scheduler` and two `dask worker` processes on localhost.

The workers run in their own folder with their own TMPDIR and without the client's
plant_src/ build: the FMU reaches them as bytes with the tasks, and the samples come back
to the client, which writes every file.
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fatcosim.engine.results import read_csv
from fatcosim.engine.tasks import SCHEDULER_ENV, Engine, EngineError, RunSpec
from fatcosim.scenario.schema import load_scenario
from fatcosim.studies.report import generate_report

ROOT = Path(__file__).resolve().parents[1]
S40K = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"
DASK = [sys.executable, "-m", "distributed.cli.dask_scheduler"]


def _wait(cond, timeout, what):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """(address, worker TMPDIR) of a scheduler and two single-threaded workers."""
    base = tmp_path_factory.mktemp("dask")
    sched_file = base / "scheduler.json"
    wdir = base / "workers"
    (wdir / "tmp").mkdir(parents=True)
    env = dict(os.environ, TMPDIR=str(wdir / "tmp"))
    env.pop(SCHEDULER_ENV, None)
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                               "--port", "0", "--no-dashboard", "--scheduler-file", str(sched_file)],
                              cwd=base, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        _wait(lambda: sched_file.is_file() and sched_file.stat().st_size > 0, 60, "the scheduler")
        address = json.loads(sched_file.read_text())["address"]
        for i in range(2):
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1", "--nthreads", "1",
                 "--no-dashboard", "--name", f"w{i}", "--local-directory", str(wdir / f"w{i}")],
                cwd=wdir, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client
        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=60)
        yield address, wdir / "tmp"
    finally:
        for p in reversed(procs):
            p.send_signal(signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_report_on_an_external_cluster(cluster, tmp_path, plant_fmu, fault_fmus):
    address, worker_tmp = cluster
    crash = tmp_path / "crash.toml"
    crash.write_text(re.sub(r'(?m)^name = .*$', 'name = "crash"', S40K.read_text())
                     + f"\n[plant]\nfmu = '{fault_fmus['segv']}'\n")
    out = tmp_path / "rep"
    status = generate_report([S40K, crash, S40K.with_name("4.1_ke10k.toml")], out, fmu=plant_fmu, scheduler=address)
    assert (status.complete, status.finished, status.failed) == (True, 3, 1)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["engine"] == {"engine": "dask", "scheduler": address, "workers": 2, "local_cluster": False}
    sc = summary["scenarios"]
    assert sc["4.1_ke40k"]["status"] == sc["4.1_ke10k"]["status"] == "complete"
    assert sc["crash"]["status"] == "crashed" and "SIGSEGV" in sc["crash"]["reason"]
    assert sc["4.1_ke40k"]["metrics"]["max_abs_ef"] == pytest.approx(0.092, abs=1e-3)
    # the runs happened on the workers (both of them took part or at least one did), from shipped bytes
    assert {m["metrics"]["worker"] for m in sc.values()} <= set(_worker_addresses(address))
    shipped = list(worker_tmp.glob("fatcosim-fmus-*/*/FingerPlant.fmu"))
    assert len(shipped) == 2  # the healthy plant and the crashing one, by content
    assert len(read_csv(out / "runs" / "4.1_ke40k" / "result.csv")["time"]) == 601
    assert "Ran on: the Dask scheduler at" in (out / "report.md").read_text()


def test_engine_through_the_environment_variable(cluster, plant_fmu, monkeypatch):
    address, _ = cluster
    monkeypatch.setenv(SCHEDULER_ENV, address)
    specs = [RunSpec(load_scenario(S40K, [f"plant.fmu='{plant_fmu}'", f"controller.k_f={k}"]), f"kf{k}",
                     keep_samples=False) for k in (20, 25, 30, 35)]
    with Engine() as engine:
        assert engine.info["scheduler"] == address and engine.info["workers"] == 2
        out = {o.label: o for o in engine.run_many(specs)}
    assert all(o.status == "complete" and o.columns is None for o in out.values())
    assert out["kf30"].metrics["max_abs_ef"] == pytest.approx(0.092, abs=1e-3)
    assert len({o.metrics["max_abs_ef"] for o in out.values()}) == 4


def test_no_scheduler_there_is_one_line_exit_2(tmp_path, capsys):
    from fatcosim.cli import main
    assert main(["report", str(S40K), "--out", str(tmp_path / "r"), "--scheduler", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: cannot use the Dask scheduler at tcp://127.0.0.1:9"), err
    with pytest.raises(EngineError):
        Engine(scheduler="tcp://127.0.0.1:9").start()


def _worker_addresses(address):
    from distributed import Client
    with Client(address, timeout="30s") as c:
        return list(c.scheduler_info()["workers"])
