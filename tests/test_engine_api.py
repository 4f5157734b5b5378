"""The engine's small API: specs in, one outcome per spec out, with a status."""
from pathlib import Path

from fatcosim.engine.tasks import STATUSES, Engine, RunSpec
from fatcosim.scenario.schema import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"


def test_outcomes_carry_status_and_metrics(plant_fmu):
    ok = load_scenario(SCEN, [f"plant.fmu={plant_fmu}", "run.stop_time=0.2"])
    # the paper's K sampled at 1 ms diverges within a few samples: a diverged run
    bad = load_scenario(SCEN, [f"plant.fmu={plant_fmu}", "run.stop_time=0.2", "controller.K=[4200, 500]"])
    with Engine(jobs=1) as engine:
        out = {o.label: o for o in engine.run_many([RunSpec(ok, "ok"), RunSpec(bad, "bad", keep_samples=False)])}
    assert set(out) == {"ok", "bad"}
    assert out["ok"].status == "complete" == out["ok"].metrics["status"]
    assert out["ok"].columns is not None and len(out["ok"].columns["time"]) == 201
    assert out["bad"].status == "diverged" and out["bad"].columns is None
    assert out["bad"].metrics["t_fail"] < 0.2
    assert all(o.status in STATUSES for o in out.values())


def test_short_runs_are_grouped_into_tasks_and_all_come_back(plant_fmu):
    from fatcosim.engine.tasks import BATCH_STEPS, _batches

    short = load_scenario(SCEN, [f"plant.fmu={plant_fmu}", "run.stop_time=0.05"])  # 51 samples
    specs = [RunSpec(short, f"s{i}", keep_samples=False) for i in range(10)]
    # at most enough per task to give each of 2 workers two tasks: ceil(10 / 4) = 3
    assert [len(g) for g in _batches(specs, 2, None)] == [3, 3, 3, 1]
    assert [len(g) for g in _batches(specs, 2, 4)] == [4, 4, 2]
    long = RunSpec(load_scenario(SCEN, ["run.stop_time=30"]), "long")  # 30,001 samples > BATCH_STEPS
    assert [len(g) for g in _batches([long, long, *specs[:2]], 1, None)] == [1, 1, 2]
    assert 30_001 > BATCH_STEPS
    with Engine(jobs=1) as engine:
        out = {o.label: o for o in engine.run_many(specs, batch=4)}
    assert sorted(out) == sorted(s.key for s in specs)
    assert all(o.status == "complete" and o.metrics["steps"] == 50 for o in out.values())


def test_the_dask_start_is_shown():
    """Issue 23: the Dask start-up was silent (seconds with nothing on the screen)."""
    import io
    import re
    from fatcosim.engine.tasks import Engine

    buf = io.StringIO()
    with Engine(jobs=1, scheduler=None, stream=buf) as engine:
        assert buf.getvalue() == ""  # issue 24: the local cluster starts only when runs need it
        engine.start()
    lines = buf.getvalue().splitlines()
    assert lines[0] == "starting a local Dask cluster of 1 worker process(es) ..."
    assert re.fullmatch(r"\.\.\. Dask up in \d+\.\d s", lines[1])
    quiet = io.StringIO()
    with Engine(scheduler="inline", stream=None):
        pass
    assert quiet.getvalue() == ""


def test_a_few_runs_start_no_cluster_and_give_the_clusters_results(plant_fmu, monkeypatch):
    """Issue 24: up to LOCAL_RUNS runs go to the engine's own plant children (no Dask); more start
    the local cluster. Both give the same metrics and samples, bit for bit."""
    import fatcosim.engine.tasks as tasks

    specs = [RunSpec(load_scenario(SCEN, [f"plant.fmu={plant_fmu}", "run.stop_time=0.3", f"controller.k_f={k}"]),
                     f"k{k}") for k in (20, 30, 40)]
    assert len(specs) <= tasks.LOCAL_RUNS
    with Engine(jobs=2) as engine:
        local = {o.label: o for o in engine.run_many(specs)}
        again = {o.label: o for o in engine.run_many(specs)}  # the same children, warm, FMUs reset
        assert engine.client is None and engine.info == {"engine": "local", "scheduler": None, "workers": 2,
                                                         "local_cluster": False}
    monkeypatch.setattr(tasks, "LOCAL_RUNS", 2)  # three runs: more than the rule allows
    with Engine(jobs=2) as engine:
        dask = {o.label: o for o in engine.run_many(specs)}
        assert engine.info["engine"] == "dask" and engine.info["local_cluster"] is True
    assert sorted(local) == sorted(dask) == sorted(again) == [s.key for s in specs]
    for k in local:
        assert local[k].status == dask[k].status == "complete"
        for name, col in local[k].columns.items():
            assert col.tobytes() == dask[k].columns[name].tobytes() == again[k].columns[name].tobytes(), (k, name)
        assert local[k].metrics["max_abs_ef"] == dask[k].metrics["max_abs_ef"]
    assert len({local[k].metrics["max_abs_ef"] for k in local}) == 3  # three different runs
