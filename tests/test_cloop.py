"""The master's C loop (engine/cloop.py, engine/native/fat_loop.c) against the Python loop.

The Python loop is the definition. The C loop repeats it operation by operation, so every
recorded column must be equal to the last bit (not to a tolerance) and every stop must give
the same reason, time and samples: any transcription slip shows up as a difference here.
"""
from __future__ import annotations

import ctypes
import math
from pathlib import Path

import numpy as np
import pytest

from fatcosim import native
from fatcosim.engine import cloop
from fatcosim.engine.master import make_controller, open_plant, run_scenario, run_stream
from fatcosim.scenario.schema import load_scenario

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper"
EXAMPLES = ROOT / "scenarios" / "examples"
#: metrics that may differ between two runs of the same samples (timing, which loop ran)
_TIMING = {"wall_s", "us_per_step", "loop", "loop_python_why"}


def _both(s, fmu):
    py = run_scenario(s, fmu=fmu, loop="python")
    c = run_scenario(s, fmu=fmu)
    return py, c


def assert_same_run(py, c):
    """Every column bit for bit (NaN where NaN) and every metric but timing equal."""
    assert c.metrics["loop"] == "c", c.metrics.get("loop_python_why")
    assert py.metrics["loop"] == "python"
    assert py.columns.keys() == c.columns.keys()
    for name in py.columns:
        a, b = py.columns[name], c.columns[name]
        assert a.shape == b.shape, name
        assert np.array_equal(a, b, equal_nan=True), (name, np.flatnonzero(~((a == b) | (np.isnan(a) & np.isnan(b))))[:5])
    ma = {k: v for k, v in py.metrics.items() if k not in _TIMING}
    mb = {k: v for k, v in c.metrics.items() if k not in _TIMING}
    assert ma == mb


def _paper_and_examples():
    files = sorted(PAPER.glob("*.toml")) + [p for p in sorted(EXAMPLES.glob("*.toml")) if "pythonfmu" not in p.name]
    assert len(files) >= 23
    return files


@pytest.mark.parametrize("path", _paper_and_examples(), ids=lambda p: p.stem)
def test_c_loop_records_what_the_python_loop_records(path, plant_fmu):
    assert_same_run(*_both(load_scenario(path), plant_fmu))


@pytest.mark.slow
@pytest.mark.parametrize("folder", ["paper-gains", "paper-gains-TF1"])
def test_c_loop_at_the_paper_gains(folder, plant_fmu):
    """h = 1 us, cut to 0.1 s: contact at 0.079 s and 21,000 samples of contact (every 100th kept)."""
    for path in sorted((ROOT / "scenarios" / folder).glob("*.toml"))[:3]:
        assert_same_run(*_both(load_scenario(path, ["run.stop_time=0.1"]), plant_fmu))


@pytest.fixture(scope="module")
def plant3(tmp_path_factory):
    from fatcosim.plant.build import build_fmu3
    return build_fmu3(tmp_path_factory.mktemp("cloop3") / "FingerPlant3.fmu", force=True)


@pytest.mark.parametrize("name", ["4.1_ke40k", "4.2.3_case3", "4.4_robust4_nb3"])
def test_c_loop_on_the_fmi3_plant(name, plant3):
    py, c = _both(load_scenario(PAPER / f"{name}.toml"), plant3)
    assert c.metrics["plant_fmi_version"] == 3
    assert_same_run(py, c)


_MAPPED = """
[plant.variables]
tau1 = {name = "tau1", factor = 1.25, offset = 0.01}
tau2 = {name = "tau2", factor = 0.8}
q1 = "q1"
q2 = "q2"
dq1 = "dq1"
dq2 = "dq2"
x = {name = "x", factor = 1.0, offset = 1e-4}
y = "y"
vx = "vx"
vy = "vy"
f_e = {name = "f_e", factor = 0.9}
x_e = "x_e"
k_e = "k_e"
"""


def test_c_loop_applies_factors_and_offsets_as_python_does(plant_fmu, tmp_path):
    """A mapped plant: the inputs go out as (tau - o) / f and the outputs come in as f y + o."""
    text = (PAPER / "4.1_ke40k.toml").read_text()
    text = text.replace("\n[run]", _MAPPED + "\n[run]", 1)
    path = tmp_path / "mapped.toml"
    path.write_text(text)
    s = load_scenario(path)
    assert s.plant.variables["f_e"].factor == 0.9
    py, c = _both(s, plant_fmu)
    assert_same_run(py, c)
    plain = run_scenario(load_scenario(PAPER / "4.1_ke40k.toml"), fmu=plant_fmu)
    assert not np.array_equal(plain.columns["f_e"], c.columns["f_e"])  # the mapping did act


@pytest.mark.parametrize("limit, value, reason", [
    ("max_force", 3.0, r"\|f_e\| = .* N exceeds run.max_force = 3 N"),
    ("max_torque", 0.05, r"torque command \(.*\) N m exceeds run.max_torque = 0.05 N m"),
    ("max_position_error", 1e-4, r"position error exceeds run.max_position_error = 0.0001 m"),
])
def test_every_limit_stops_both_loops_alike(limit, value, reason, plant_fmu):
    s = load_scenario(PAPER / "4.1_ke40k.toml", [f"run.{limit}={value}"])
    py, c = _both(s, plant_fmu)
    assert_same_run(py, c)
    assert not c.stable
    assert c.metrics["status"] == "diverged"
    import re
    assert re.fullmatch(reason, c.metrics["reason"]), c.metrics["reason"]
    assert c.metrics["t_fail"] == c.columns["time"][-1]


def test_a_non_finite_torque_stops_both_loops_alike(plant_fmu, monkeypatch):
    """A NaN gain in the kernel's state gives NaN torques from the first contact sample."""
    import fatcosim.engine.master as master
    orig = master.make_controller

    def poisoned(scenario):
        ctl = orig(scenario)
        ctl.law.k_f = math.nan
        return ctl

    monkeypatch.setattr(master, "make_controller", poisoned)
    py, c = _both(load_scenario(PAPER / "4.1_ke40k.toml"), plant_fmu)
    assert_same_run(py, c)
    assert c.metrics["reason"] == "non-finite torque command"
    assert math.isnan(c.columns["tau1"][-1]) and c.columns["contact"][-1] == 1.0


@pytest.mark.parametrize("kind, reason", [
    ("nan", "non-finite plant output f_e"),
    ("error", "plant failed: .*fmi2DoStep returned Error"),
])
def test_a_lying_or_failing_plant_stops_both_loops_alike(kind, reason, fault_fmus):
    import re
    s = load_scenario(PAPER / "4.1_ke40k.toml")
    py, c = _both(s, fault_fmus[kind])
    assert_same_run(py, c)
    assert re.match(reason, c.metrics["reason"]), c.metrics["reason"]
    assert 0.3 <= c.metrics["t_fail"] <= 0.302  # the fault starts at t = 0.3 s (fault_plants.FAULT_T)


def test_a_failing_fmi3_plant_names_its_function(tmp_path):
    from fault_plants import build_fault_fmu
    fmu = build_fault_fmu("error", tmp_path, fmi_version=3)
    py, c = _both(load_scenario(PAPER / "4.1_ke40k.toml"), fmu)
    assert_same_run(py, c)
    assert "fmi3DoStep returned Error" in c.metrics["reason"]
    assert "injected fault" in c.metrics["reason"]  # the plant's own log message


def test_chunks_progress_and_interruption(plant_fmu):
    """Chunks of CHUNK rows, progress between them, and Ctrl-C (here from the sink) keeps every
    row already recorded."""
    s = load_scenario(PAPER / "4.1_ke40k.toml")
    sizes, seen = [], []
    info = run_stream(s, lambda rows: sizes.append(len(rows)), fmu=plant_fmu,
                      progress=lambda n, N: seen.append((n, N)))
    assert info["run_info"]["loop"] == "c"
    assert sizes == [256, 256, 89] and info["n_done"] == 601
    assert seen[-1] == (600, 600) and len(seen) >= 3 and all(N == 600 for _, N in seen)
    assert [n for n, _ in seen] == sorted(n for n, _ in seen)

    got = []

    def sink(rows):
        got.append(rows.copy())
        if len(got) == 2:
            raise KeyboardInterrupt

    info = run_stream(s, sink, fmu=plant_fmu)
    assert info["interrupted"] and info["reason"] == "interrupted by the user"
    assert info["n_done"] == 512 and sum(len(g) for g in got) == 512
    assert info["t_fail"] == pytest.approx(0.512)


@pytest.mark.parametrize("sets, why", [
    (['controller.implementation="reference"'], "has no C kernel"),
    (['controller.law="adaptive_pid"'], "has no C kernel"),
    (['sensor.noise=0.01'], "force sensor is not perfect"),
])
def test_what_runs_the_python_loop_says_why(sets, why, plant_fmu):
    s = load_scenario(PAPER / "4.1_ke40k.toml", ["run.stop_time=0.05", *sets])
    r = run_scenario(s, fmu=plant_fmu)
    assert r.metrics["loop"] == "python" and why in r.metrics["loop_python_why"]


def test_the_struct_layout_is_checked_against_the_c_offsets():
    cloop.load_loop()
    lib = ctypes.CDLL(str(__import__("fatcosim.native", fromlist=["x"]).library("fat_engine").ensure()))
    lib.fl_layout.argtypes, lib.fl_layout.restype = [ctypes.c_char_p], ctypes.c_long
    assert lib.fl_layout(b"sizeof") == ctypes.sizeof(cloop._FatLoop)
    assert lib.fl_layout(b"last_time") == cloop._FatLoop.last_time.offset
    assert lib.fl_layout(b"no_such_field") == -1
    with pytest.raises(AttributeError):
        lib.plant_step  # internal functions are hidden


def test_two_loops_in_one_process_do_not_interfere(plant_fmu):
    """Two runs interleaved chunk by chunk give the rows each gives alone (no globals)."""
    a = load_scenario(PAPER / "4.1_ke40k.toml")
    b = load_scenario(PAPER / "4.2.3_case3.toml")
    alone = {s.name: run_scenario(s, fmu=plant_fmu).columns for s in (a, b)}
    loops, plants, rows = [], [], {a.name: [], b.name: []}
    try:
        for s in (a, b):
            p = open_plant(s, Path(plant_fmu))
            plants.append(p)
            p.initialize(0.0, s.run.stop_time)
            r = s.run
            loops.append((s.name, cloop.CLoop(make_controller(s), p, r.start_time, r.step, r.n_steps,
                                              (r.max_force, r.max_torque, r.max_position_error), 100)))
        running = dict(loops)
        while running:
            for name, lp in list(running.items()):
                stop = lp.run()
                rows[name].append(lp.take())
                if stop != cloop.RUNNING:
                    assert stop == cloop.END
                    del running[name]
    finally:
        for p in plants:
            p.close()
    for name, chunks in rows.items():
        got = np.concatenate(chunks)
        assert np.array_equal(got[:, 9], alone[name]["f_e"]) and np.array_equal(got[:, 19], alone[name]["tau1"])


def test_a_slow_plant_still_hands_back_control_in_time(fault_fmus):
    """The 'slow' plant takes 20 ms a step from t = 0.3 s: a chunk of 256 steps would take 5 s.
    The C loop returns after 20 ms of wall time (checked every 4 steps), so an interruption
    from progress (as Ctrl-C between two calls) lands within a few samples, not at the chunk's end."""
    s = load_scenario(PAPER / "4.1_ke40k.toml")

    def progress(n, N):
        if n >= 305:
            raise KeyboardInterrupt

    got = []
    info = run_stream(s, lambda rows: got.append(len(rows)), fmu=fault_fmus["slow"], progress=progress)
    assert info["run_info"]["loop"] == "c" and info["interrupted"]
    assert 305 < info["n_done"] <= 320  # 4 steps of 20 ms per call, plus the stride of progress
    assert sum(got) == info["n_done"] and got[0] == 256  # nothing lost: the partial chunk is flushed


def test_a_library_whose_layout_differs_is_refused_naming_the_fields():
    from fatcosim import native
    with pytest.raises(native.NativeBuildError, match=r"struct layout differs .*sizeof \(C \d+, Python 1\), "
                                                      r"n \(C \d+, Python -5\)"):
        native.library("fat_engine").load("fl_layout", [("sizeof", 1), ("n", -5), ("N", cloop._FatLoop.N.offset)])


def test_without_the_loop_library_the_python_loop_runs_and_says_why(plant_fmu, tmp_path, monkeypatch):
    native.fat_kernel()  # the kernel is loaded already (a process that ran before); the loop cannot be built
    monkeypatch.setattr(cloop, "_run", None)
    monkeypatch.setenv("FATCOSIM_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("CC", "no-such-compiler")
    s = load_scenario(PAPER / "4.1_ke40k.toml", ["run.stop_time=0.05"])
    r = run_scenario(s, fmu=plant_fmu)
    assert r.metrics["loop"] == "python"
    assert "the engine's C loop is unavailable: C compiler 'no-such-compiler' not found" in r.metrics["loop_python_why"]
    assert r.stable and len(r.columns["time"]) == 51
