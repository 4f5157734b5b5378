"""The master loop end to end on the plant FMU: paper figures, divergence, failures, cleanup."""
import math
import re
from pathlib import Path

import numpy as np
import pytest

from fatcosim.engine.master import run_scenario
from fatcosim.plant.fmu import FMUPlant, PlantError
from fatcosim.plant.opening import open_plant as open_fmu
from fatcosim.scenario.schema import load_scenario
from fmu_edit import rewrite_model_description

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper"
PAPER_GAINS_AT_1MS = ["controller.K=[4200, 500]", "controller.K1=[10, 30]", "controller.K2=[20, 10]",
                      "controller.K3=[7000, 3000]", "controller.k_f=10"]


@pytest.fixture(scope="module")
def fmu(plant_fmu):
    return plant_fmu


@pytest.fixture(scope="module")
def run_40k(fmu):
    return run_scenario(load_scenario(PAPER / "4.1_ke40k.toml"), fmu=fmu)


def test_ke40k_reproduces_the_independent_figures(run_40k):
    m = run_40k.metrics
    assert m["stable"] and m["steps"] == 600
    # docs/equations.md §7: 0.0920 / 0.0591 N, quoted to 4 decimals (rounding 5e-5 N); the paper claims < 0.1 N
    assert m["max_abs_ef"] == pytest.approx(0.0920, abs=5e-5)
    assert m["max_abs_ef"] < 0.1
    assert m["rms_ef"] == pytest.approx(0.0591, abs=5e-5)
    # first contact sample: the wall (60) is at 0.03738 m when x_d reaches it near 0.08 s
    assert m["t_contact"] == pytest.approx(0.079, abs=0.5e-3)
    # §7: y error about 0.85-0.99 mm at 1 ms (no gravity compensation in (57))
    assert 0.8e-3 < m["max_abs_ey"] < 1.0e-3


def test_ke40k_trace_is_consistent(run_40k):
    c = run_40k.columns
    t = c["time"]
    # counted grid t_n = n h, exactly
    np.testing.assert_array_equal(t, np.arange(601) * 1e-3)
    contact = c["contact"] > 0.5
    # contact is latched: once on, never off
    first = np.argmax(contact)
    assert contact[first:].all() and not contact[:first].any()
    # e_f = f_e - f_d and the true wall follows (60)
    np.testing.assert_allclose(c["e_f"][contact], (c["f_e"] - c["f_d"])[contact], atol=1e-12)
    np.testing.assert_allclose(c["x_e"], 0.004 * np.sin(2 * np.pi * (t - 0.0833) / (2 / 3)) + 0.0375, atol=1e-12)
    # f_e = k_e max(0, x - x_e) measured at the same instant
    np.testing.assert_allclose(c["f_e"], 40000 * np.maximum(0.0, c["x"] - c["x_e"]), atol=1e-9)
    # in steady contact the finger presses 25 N: penetration 25/40000 m
    late = t > 0.3
    np.testing.assert_allclose(c["x"][late] - c["x_e"][late], 25 / 40000, atol=0.2 / 40000)


@pytest.mark.slow
def test_ke10k_against_the_independent_figure(fmu):
    m = run_scenario(load_scenario(PAPER / "4.1_ke10k.toml"), fmu=fmu).metrics
    assert m["stable"]
    # docs/equations.md §7 gives 1.0505 / 0.1652 N on the 1 ms control samples (as ours; its old 1.052 /
    # 0.162 were taken on the plant's 0.1 ms grid, docs/reproduction.md): agreement to the quoted
    # 4 decimals (rounding 5e-5 N)
    assert m["max_abs_ef"] == pytest.approx(1.0505, abs=5e-5)
    assert m["rms_ef"] == pytest.approx(0.1652, abs=5e-5)
    assert m["max_abs_ef"] > 0.1  # the paper's "< 0.1 N" does not hold here


def test_paper_gains_diverge_at_1ms_and_are_caught(fmu):
    s = load_scenario(PAPER / "4.1_ke40k.toml", PAPER_GAINS_AT_1MS)
    r = run_scenario(s, fmu=fmu)
    m = r.metrics
    assert not m["stable"]
    # docs/equations.md §6: diverges within about 3 ms; caught within a few samples
    assert m["t_fail"] <= 0.005
    assert "exceeds" in m["reason"] or "non-finite" in m["reason"]
    # everything up to the failure is kept, the failing sample included
    assert len(r.columns["time"]) == m["steps"] + 1
    assert r.columns["time"][-1] == pytest.approx(m["t_fail"])
    assert m["max_abs_ef"] is None  # never reached t_eval


def test_missing_fmu_names_the_path(tmp_path):
    s = load_scenario(PAPER / "4.1_ke40k.toml", [f"plant.fmu='{tmp_path / 'nope.fmu'}'"])
    with pytest.raises(PlantError, match="nope.fmu: no such FMU file"):
        run_scenario(s)


def test_not_an_fmu_names_the_path(tmp_path):
    bad = tmp_path / "garbage.fmu"
    bad.write_bytes(b"this is not a zip file")
    with pytest.raises(PlantError, match="garbage.fmu: not a readable FMU"):
        FMUPlant(bad)


def test_model_exchange_only_fmu_gets_the_me_runner(fmu, tmp_path):
    """Issue 11: an ME-only FMU is no longer refused; FMUPlant hands it to the Model Exchange
    runner (tests/test_plant_me.py checks what it computes). One with neither interface is
    refused, saying what it offers."""
    from fatcosim.plant.me import MEPlant

    me = tmp_path / "me_only.fmu"
    rewrite_model_description(fmu, me, lambda xml: re.sub(r"\s*<CoSimulation\b.*?</CoSimulation>",
                                                          "", xml, count=1, flags=re.S))
    with open_fmu(me) as plant:
        assert isinstance(plant, MEPlant)
    with pytest.raises(PlantError, match="has no co-simulation interface \\(it offers Model Exchange\\)"):
        FMUPlant(me)  # the co-simulation plant itself does not turn into another class
    neither = tmp_path / "neither.fmu"
    rewrite_model_description(me, neither, lambda xml: re.sub(
        r"\s*<ModelExchange\b.*?</ModelExchange>", "", xml, count=1, flags=re.S))
    with pytest.raises(PlantError, match="has no co-simulation interface \\(it offers none\\)"):
        open_fmu(neither)


def test_contract_violations_reported_together(fmu, tmp_path):
    bad = tmp_path / "renamed.fmu"
    rewrite_model_description(fmu, bad, lambda x: x.replace('name="f_e"', 'name="force"')
                               .replace('name="tau2"', 'name="torque2"'))
    with pytest.raises(PlantError) as info:
        FMUPlant(bad)
    msg = str(info.value)
    assert "f_e: missing" in msg and "tau2: missing" in msg and "renamed.fmu" in msg


def test_unknown_parameter_named(fmu):
    with pytest.raises(PlantError, match="bogus: no such variable"):
        FMUPlant(fmu, {"bogus": 1.0})


def test_plant_freed_and_files_removed_when_the_controller_raises(fmu, monkeypatch):
    import fatcosim.engine.master as master
    s = load_scenario(PAPER / "4.1_ke40k.toml")
    made = []
    real_open = master.open_plant

    def spy(*a, **k):
        plant = real_open(*a, **k)
        made.append(plant)
        return plant

    calls = {"n": 0}
    ctl_class = type(master.make_controller(s).law)  # the law class the scenario's implementation uses
    orig_step = ctl_class.step

    def boom(self, t, m):
        calls["n"] += 1
        if calls["n"] == 10:
            raise RuntimeError("controller bug")
        return orig_step(self, t, m)

    monkeypatch.setattr(master, "open_plant", spy)
    monkeypatch.setattr(ctl_class, "step", boom)
    with pytest.raises(RuntimeError, match="controller bug"):
        run_scenario(s, fmu=fmu, loop="python")  # the patched step runs in the Python loop
    plant = made[0]
    assert plant._fmu is None and plant._unzip is None


def test_no_call_after_fatal(fmu):
    plant = FMUPlant(fmu)
    plant.initialize(0.0, 0.6)
    calls = []
    real = plant._fmu
    plant._fatal = True

    class Recorder:
        def __getattr__(self, name):
            calls.append(name)
            return getattr(real, name)

    plant._fmu = Recorder()
    plant.close()
    assert calls == []
    real.freeInstance()  # clean up the real instance ourselves


def test_bad_input_in_the_middle_is_reported_not_raised(fmu, monkeypatch):
    """A non-finite torque stops the run with the reason; the FMU never sees it."""
    import fatcosim.engine.master as master
    s = load_scenario(PAPER / "4.1_ke40k.toml")
    ctl_class = type(master.make_controller(s).law)  # the law class the scenario's implementation uses
    orig_step = ctl_class.step
    calls = {"n": 0}

    def nan_at_20(self, t, m):
        calls["n"] += 1
        tau = orig_step(self, t, m)
        return (math.nan, tau[1]) if calls["n"] == 20 else tau

    monkeypatch.setattr(ctl_class, "step", nan_at_20)
    r = run_scenario(s, fmu=fmu, loop="python")  # the patched step runs in the Python loop
    assert not r.stable and r.metrics["reason"] == "non-finite torque command"
    assert r.metrics["t_fail"] == pytest.approx(0.019)
