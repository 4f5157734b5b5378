"""One plant, its own code (issue 19, item 4): two FMUs never share loaded code in one child.

Two PythonFMU fingers built from scripts of the same name with the same class: the second
one segfaults in its step from t = 0.25 s. PythonFMU runs the slave module in the process's
own interpreter and imports it once by name, so a child that loaded the first would serve
the second with the first one's code (the second reported ``complete`` with the first's
numbers). Each must give its own result: the healthy one ``complete``, the other
``crashed`` with every sample up to 0.25 s.
"""
import json
import re
import shutil
from pathlib import Path

import pytest

from fatcosim.cli import main
from fatcosim.engine.child import ChildRunner, fmu_facts
from fatcosim.engine.results import read_csv
from fatcosim.engine.stream import Recorder
from fatcosim.engine.tasks import Engine, RunSpec
from fatcosim.scenario.schema import load_scenario

pytest.importorskip("pythonfmu")
import pythonfmu_plant  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PY_SCENARIO = ROOT / "scenarios" / "examples" / "4.1_ke40k_pythonfmu.toml"
S40K = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"
#: the second plant's fault time [s], and the samples up to it (t = 0 .. 0.25 s at 1 ms)
FAULT_T = 0.25
KEPT = round(FAULT_T / 1e-3) + 1

_DO_STEP = "    def do_step(self, current_time, step_size):\n"


@pytest.fixture(scope="module")
def twins(tmp_path_factory) -> dict[str, Path]:
    """``ok`` and ``segv``: PythonFMU fingers of the same script name and class name."""
    base = tmp_path_factory.mktemp("twins")
    src = pythonfmu_plant.FINGER_SCRIPT.read_text()
    assert _DO_STEP in src
    bad = src.replace(_DO_STEP, _DO_STEP + f"        if current_time >= {FAULT_T} - 1e-9:\n"
                                           "            import ctypes\n"
                                           "            ctypes.string_at(0)  # SIGSEGV\n", 1)
    (base / "segv-src").mkdir()
    script = base / "segv-src" / pythonfmu_plant.FINGER_SCRIPT.name  # the same module name
    script.write_text(bad)
    ok = pythonfmu_plant.build(pythonfmu_plant.FINGER_SCRIPT, base / "ok")
    segv = pythonfmu_plant.build(script, base / "segv")
    assert ok.name == segv.name  # the same file name too: only the content differs
    return {"ok": ok, "segv": segv}


def _scenario_file(folder: Path, name: str, fmu: Path) -> Path:
    text = re.sub(r'(?m)^name = .*$', f'name = "{name}"', PY_SCENARIO.read_text())
    text = re.sub(r'(?m)^fmu = .*$', f"fmu = '{fmu}'", text)
    f = folder / f"{name}.toml"
    f.write_text(text)
    return f


def _check_twins(status: dict, samples: dict, reasons: dict) -> None:
    assert status["tp_ok"] == "complete", reasons["tp_ok"]
    assert status["tp_segv"] == "crashed", reasons["tp_segv"]
    assert "SIGSEGV" in reasons["tp_segv"]
    assert samples["tp_ok"] == 601
    assert samples["tp_segv"] == KEPT  # at most the step in progress is lost


def test_fmu_facts_tell_python_fmus_apart(twins, plant_fmu, tmp_path):
    d_ok, py_ok = fmu_facts(twins["ok"])
    d_bad, py_bad = fmu_facts(twins["segv"])
    d_c, py_c = fmu_facts(plant_fmu)
    assert py_ok and py_bad and not py_c
    assert len({d_ok, d_bad, d_c}) == 3
    copy = tmp_path / "copy.fmu"
    shutil.copyfile(twins["ok"], copy)
    assert fmu_facts(copy) == (d_ok, True)  # by content, not by path


@pytest.mark.parametrize("order", [("tp_ok", "tp_segv"), ("tp_segv", "tp_ok")])
def test_run_gives_each_twin_its_own_result(twins, tmp_path, capsys, order):
    files = {"tp_ok": _scenario_file(tmp_path, "tp_ok", twins["ok"]),
             "tp_segv": _scenario_file(tmp_path, "tp_segv", twins["segv"])}
    out = tmp_path / "out"
    assert main(["run", *(str(files[k]) for k in order), "--out", str(out), "--quiet", "--no-plots"]) == 1
    capsys.readouterr()
    metrics = {k: json.loads((out / k / "metrics.json").read_text()) for k in files}
    _check_twins({k: m["status"] for k, m in metrics.items()},
                 {k: len(read_csv(out / k / "result.csv")["time"]) for k in files},
                 {k: m["reason"] for k, m in metrics.items()})


def test_one_runner_starts_a_child_per_python_fmu(twins, plant_fmu):
    """The runner's child that has loaded a Python-based FMU loads no other FMU, and such an
    FMU is not loaded by a child that has loaded another: the C plant before and after the
    twins gets a fresh child each time; the same C plant twice keeps its child."""
    c40 = load_scenario(S40K, [f"plant.fmu='{plant_fmu}'", "run.stop_time=0.05"])
    py = {k: load_scenario(PY_SCENARIO, [f"plant.fmu='{twins[k]}'", "run.stop_time=0.05"]) for k in twins}
    pids = []
    with ChildRunner() as runner:
        for s, fmu in ((c40, plant_fmu), (c40, plant_fmu), (py["ok"], twins["ok"]), (py["ok"], twins["ok"]),
                       (py["segv"], twins["segv"]), (c40, plant_fmu)):
            rec = Recorder(s)
            r = runner.run(s, fmu, rec.add)
            assert r["kind"] == "done", r
            pids.append(runner.proc.pid)
    assert pids[0] == pids[1] and pids[2] == pids[3]
    assert len({pids[0], pids[2], pids[4], pids[5]}) == 4


def test_engine_on_dask_gives_each_twin_its_own_result(twins):
    """The same on one Dask worker (one child process serves its tasks)."""
    specs = [RunSpec(load_scenario(PY_SCENARIO, [f"plant.fmu='{twins['ok']}'", "name='tp_ok'"]), "tp_ok"),
             RunSpec(load_scenario(PY_SCENARIO, [f"plant.fmu='{twins['segv']}'", "name='tp_segv'"]), "tp_segv")]
    with Engine(jobs=1) as engine:
        out = {o.label: o for o in engine.run_many(specs, batch=2)}
    assert out["tp_ok"].metrics["worker"] == out["tp_segv"].metrics["worker"]
    _check_twins({k: o.status for k, o in out.items()}, {k: len(o.columns["time"]) for k, o in out.items()},
                 {k: o.metrics["reason"] for k, o in out.items()})


def test_same_path_new_content_is_a_new_plant(plant_fmu, fault_fmus, tmp_path):
    """An FMU file replaced in place (same path, same name) by other content is loaded anew."""
    path = tmp_path / "FingerPlant.fmu"
    shutil.copyfile(plant_fmu, path)
    s = load_scenario(S40K, [f"plant.fmu='{path}'"])
    with ChildRunner() as runner:
        first = runner.run(s, path, Recorder(s).add)
        shutil.copyfile(fault_fmus["nan"], path)
        rec = Recorder(s)
        second = runner.run(s, path, rec.add)
    assert first["kind"] == "done" and first["info"]["reason"] is None
    assert second["kind"] == "done" and "non-finite plant output f_e" in second["info"]["reason"]
