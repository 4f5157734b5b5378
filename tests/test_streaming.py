"""Streamed recording: derived columns, incremental metrics, decimation, load-time bounds."""
import io
import math
import re
from pathlib import Path

import numpy as np
import pytest

from fatcosim.engine import master
from fatcosim.engine.derived import DERIVED, MEASURED, derive, profile_values
from fatcosim.engine.results import COLUMNS, compute_metrics, read_csv, thin_columns, write_csv
from fatcosim.engine.stream import MetricsAccumulator, Recorder
from fatcosim.scenario.profiles import Chirp, Profile, Quintic, Sine
from fatcosim.scenario.schema import MAX_STEPS, ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper"


@pytest.mark.parametrize("name, sets", [
    ("4.1_ke40k", []), ("4.2.1_case1", []), ("4.2.4_case4", []), ("4.4_robust4_nb3", []),
    ("../examples/fd_chirp", []),
    # the other control laws, and a noisy, delayed force sensor (the recorded e_f is the true one)
    ("../baselines/4.1_ke40k__impedance", []), ("../baselines/4.1_ke40k__adaptive_pid", []),
    ("../baselines/4.1_ke40k__switched_stiffness", []),
    ("4.1_ke40k", ["sensor.noise=0.05", "sensor.delay_samples=2"]),
])
def test_derived_columns_equal_the_controllers_values(name, sets, plant_fmu, monkeypatch):
    """x_d, y_d, f_d, e_f, e_y computed per chunk in numpy equal what the controller held
    at each sample, to 1e-12 (same formulas; numpy and math sin/interp differ by ulps)."""
    seen = []
    real = master.make_controller

    def spying(scenario):
        ctl = real(scenario)
        step = ctl.step

        def recorded_step(t, m):
            tau = step(t, m)
            seen.append((ctl.x_d, ctl.y_d, ctl.f_d, ctl.e_f, m[5] - ctl.y_d))
            return tau
        ctl.step = recorded_step
        return ctl

    monkeypatch.setattr(master, "make_controller", spying)
    s = load_scenario(PAPER / f"{name}.toml", sets)
    chunks = []
    info = master.run_stream(s, chunks.append, fmu=plant_fmu, chunk=97, loop="python")  # the spy is Python
    assert info["reason"] is None and all(len(c) <= 97 for c in chunks)
    rows = np.concatenate(chunks)
    assert rows.shape == (s.run.n_steps + 1, len(MEASURED))
    cols = derive(rows, s.references)
    want = np.array(seen)
    for j, c in enumerate(DERIVED):
        np.testing.assert_allclose(cols[c], want[:, j], rtol=0, atol=1e-12, err_msg=c)


@pytest.mark.parametrize("p", [
    Profile(table=((0.0, 1.0), (0.2, 3.0), (0.5, -1.0)), offset=0.5, amplitude=0.2, period=0.3, phase=0.05,
            start=0.1),
    Profile(),
    Profile(amplitude=1e-3, period=2 / 3, phase=0.0833),
    Quintic(0.034, 0.04, 0.05, 0.1),
    # a jump at 0.2 s (right-continuous), pchip between, two more sines, a chirp from 0.13 s
    Profile(table=((0.0, 0.0), (0.1, 2.0), (0.2, 3.0), (0.2, -1.0), (0.4, 0.5), (0.6, 0.0)),
            interpolation="pchip", amplitude=0.1, period=0.25, sines=(Sine(0.3, 0.07, 0.01), Sine(-0.2, 1.3)),
            chirp=Chirp(5.0, 2.0, 8.0, 0.13), start=0.05),
    Profile(table=((0.0, 1.0), (0.3, 1.0), (0.3, 2.0)), chirp=Chirp(1.0, 0.0, 100.0, 0.0)),
])
def test_profile_values_vectorised_equal_eval(p):
    t = np.concatenate([np.arange(0, 7001) * 1e-4 - 0.05, [0.2, 0.3, 0.13, 0.05]])  # and exactly at the kinks
    np.testing.assert_allclose(profile_values(p, t), [p.eval(x)[0] for x in t], rtol=0, atol=1e-12)


def _full_columns(plant_fmu, name="4.1_ke40k"):
    return master.run_scenario(load_scenario(PAPER / f"{name}.toml"), fmu=plant_fmu).columns


@pytest.mark.parametrize("chunk", [1, 13, 600, 5000])
def test_incremental_metrics_equal_the_whole_run_figures(plant_fmu, chunk):
    cols = _full_columns(plant_fmu)
    whole = compute_metrics(cols, 0.15)
    acc = MetricsAccumulator(0.15)
    n = len(cols["time"])
    for i in range(0, n, chunk):
        acc.update({k: v[i:i + chunk] for k, v in cols.items()})
    got = acc.result()
    for key, value in whole.items():
        if isinstance(value, float):
            # sums of squares in another order: a few ulps
            assert got[key] == pytest.approx(value, rel=1e-13, abs=0), key
        else:
            assert got[key] == value, key


@pytest.mark.parametrize("every", [1, 7, 100, 601, 1000])
def test_recorder_keeps_what_write_csv_keeps(plant_fmu, tmp_path, every):
    s = load_scenario(PAPER / "4.1_ke40k.toml", [f"run.output_every={every}"])
    chunks = []
    master.run_stream(s, chunks.append, fmu=plant_fmu, chunk=50)
    buf = io.StringIO()
    rec = Recorder(s, csv=buf, keep=True)
    for c in chunks:
        rec.add(c)
    rec.finish()
    full = derive(np.concatenate(chunks), s.references)
    write_csv(tmp_path / "ref.csv", {c: full[c] for c in COLUMNS}, every=every)
    (tmp_path / "got.csv").write_text(buf.getvalue())
    assert (tmp_path / "got.csv").read_text() == (tmp_path / "ref.csv").read_text()
    kept = rec.columns()
    assert rec.n_samples == 601 and len(kept["time"]) == rec.n_kept == len(read_csv(tmp_path / "ref.csv")["time"])
    assert kept["time"][-1] == pytest.approx(0.6)


@pytest.mark.parametrize("max_rows", [1, 2, 50, 59, 60, 61, 600, 601, 10_000])
@pytest.mark.parametrize("chunk", [1, 7, 50, 601])
def test_recorder_thinned_columns_equal_thin_columns_of_all(plant_fmu, max_rows, chunk):
    """An interrupted run's columns come back thinned straight from the kept chunks (issue 19:
    the command exits within seconds after long runs); they are exactly what
    `thin_columns` takes of all the kept rows, whatever the chunking."""
    s = load_scenario(PAPER / "4.1_ke40k.toml")
    chunks = []
    master.run_stream(s, chunks.append, fmu=plant_fmu, chunk=chunk)
    rec = Recorder(s, keep=True)
    for c in chunks:
        rec.add(c)
    rec.finish()
    full = rec.columns()
    got = rec.columns(max_rows)
    want = thin_columns(full, max_rows)
    k = rec.thin_every(max_rows)
    assert k == (1 if max_rows >= 601 else -(-601 // max_rows))
    assert list(got) == list(want) == list(COLUMNS)
    for name in COLUMNS:
        np.testing.assert_array_equal(got[name], want[name])  # the same rows, bit for bit
        assert got[name].flags.c_contiguous
    n = len(got["time"])
    assert n <= max_rows + 1 and got["time"][-1] == full["time"][-1]
    if n > 2:  # a regular grid of every k-th sample, then the last
        np.testing.assert_allclose(np.diff(got["time"][:-1]), k * s.run.step, rtol=1e-9)


@pytest.mark.parametrize("override, match", [
    ("controller.B_d=[100, 110]", r"controller\.B_d: element 0 \(x\): the free-space impedance .* complex roots"),
    ("controller.basis_period=1e-320", r"controller\.basis_period: is a denormal number"),
    ("controller.basis_period=1e-12", r"controller\.basis_period: must be >= 1e-09 s"),
    ("references.y_d.period=1e-300", r"references\.y_d\.period: must be >= 1e-09 s"),
    ("references.y_d.phase=1e308", r"references\.y_d\.phase: must be <= 1000000000"),
    ("run.stop_time=1e308", r"run\.stop_time: must be <= 1000000000"),
    ("run.step=1e-300", r"run\.step: must be >= 1e-09 s"),
    ("run.step=1e-7", r"run\.step: gives 6,000,000 steps|run\.step: gives"),
    ("run.step=1e-8", r"run\.step: gives 60,000,000 steps, more than 10,000,000 .* use --force"),
    ("run.timeout=0", r"run\.timeout: must be > 0"),
    ("controller.k_e_guess=5e-324", r"controller\.k_e_guess: is a denormal number"),
])
def test_inputs_that_would_throw_at_run_time_are_refused_at_load(override, match):
    f = PAPER / "4.1_ke40k.toml"
    if override == "run.step=1e-7":  # 6 M steps: below the limit, accepted
        assert load_scenario(f, [override]).run.n_steps == 6_000_000
        return
    with pytest.raises(ScenarioError) as e:
        load_scenario(f, [override])
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"{f}: ") and re.search(match, msg), msg


def test_force_accepts_a_long_run_and_timeout_defaults():
    f = PAPER / "4.1_ke40k.toml"
    s = load_scenario(f, ["run.step=1e-8"], force=True)
    assert s.run.n_steps == 60_000_000 > MAX_STEPS
    assert s.run.timeout_s == pytest.approx(60 + 60_000)
    assert load_scenario(f, ["run.timeout=2.5"]).run.timeout_s == 2.5


def test_b_d_at_the_critical_damping_is_accepted():
    # B_d = 2 sqrt(M_d K_d): a double root, real
    s = load_scenario(PAPER / "4.1_ke40k.toml", ["controller.K_d=[2500, 2500]", "controller.B_d=[100, 100]"])
    assert s.controller.B_d == (100.0, 100.0)
    assert math.isclose(2 * math.sqrt(s.controller.M_d[0] * s.controller.K_d[0]), 100.0)


def test_the_metrics_do_not_depend_on_how_the_chunks_arrive():
    """The plant's process hands rows over in chunks whose sizes depend on timing; the RMS sums are
    taken over whole BATCH blocks counted from the first sample, so every chunking gives the same
    figures to the last bit (before, 4.x_nosigma_nb3's rms_ef took two values an ulp apart)."""
    from fatcosim.engine.stream import BATCH, Recorder

    s = load_scenario(PAPER / "4.1_ke40k.toml")
    rng = np.random.default_rng(3)
    n = 3 * BATCH + 123
    rows = rng.normal(size=(n, len(MEASURED)))
    rows[:, MEASURED.index("time")] = s.run.t_eval + 1e-3 * np.arange(n)
    rows[:, MEASURED.index("contact")] = 1.0
    # magnitudes from 1e-6 to 1e6: a sum of their squares depends on how it is split
    for c in ("f_e", "y"):
        rows[:, MEASURED.index(c)] *= 10.0 ** rng.uniform(-6, 6, n)
    results = []
    for sizes in ([1000], [BATCH], [1], [4097, 5, 300], list(rng.integers(1, 3000, 50))):
        rec = Recorder(s)
        i = k = 0
        while i < n:
            step = int(sizes[k % len(sizes)])
            rec.add(rows[i:i + step])
            i += step
            k += 1
        rec.finish()
        results.append(rec.metrics.result())
    assert all(r == results[0] for r in results[1:]), results
    assert results[0]["n_eval"] == n
