"""`fatcosim export ssp`: the closed loop as an SSP archive, run in libcosim (an independent C++
fixed-step master, libcosimpy), against fatcosim's own loop with ``run.coupling = "jacobi"``."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fatcosim.cli import main
from fatcosim.engine.master import run_scenario
from fatcosim.export import ExportError
from fatcosim.export.controller import INTEGERS, REALS, start_values
from fatcosim.export.ssp import CONNECTIONS, plant_parameters, write_ssp
from fatcosim.plant.environment import env_parameters
from fatcosim.scenario.schema import PlantVariable, load_scenario
from jacobi_loop import fmpy_jacobi

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper"
SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"


def _scenario(name, plant_fmu, *sets):
    s = load_scenario(PAPER / f"{name}.toml", list(sets))
    return dataclasses.replace(s, plant=dataclasses.replace(s.plant, fmu=str(plant_fmu)))


def _libcosim_f_e(ssp: Path, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """(times, f_e) of the plant at every communication point t_0 .. t_N of libcosim's run."""
    lc = pytest.importorskip("libcosimpy", reason="libcosimpy (the test extra) is not installed")
    del lc
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_ssp_file(str(ssp))
    series, last = CosimObserver.create_time_series(), CosimObserver.create_last_value()
    ex.add_observer(series)
    ex.add_observer(last)
    slaves = {s.name.decode(): s.index for s in ex.slave_infos()}
    plant = slaves["plant"]
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(plant)}["f_e"]
    series.start_time_series(plant, value_reference=vr, variable_type=CosimVariableType.REAL)
    f_e, t = [], []
    for k in range(n_steps):  # t_1 .. t_N, each after its step
        assert ex.step()
        if k == 0:  # t_0: the series' first sample, recorded after initialization
            # (libcosimpy 0.0.6 returns sample_count - 1 samples: ask for 2, keep step 0)
            times_ns, steps, values = series.time_series_real_samples(plant, vr, from_step=0,
                                                                      sample_count=2)
            assert list(steps)[:1] == [0] and list(times_ns)[:1] == [0]
            f_e.append(values[0])
            t.append(0.0)
        f_e.append(last.last_real_values(plant, [vr])[0])
        t.append(ex.status().current_time / 1e9)
    f_e, t = np.array(f_e), np.array(t)
    return t, f_e


def test_ssp_holds_the_loop_and_the_scenarios_values(plant_fmu, tmp_path):
    s = _scenario("4.1_ke40k", plant_fmu)
    ssp = write_ssp(s, tmp_path / "case.ssp")
    zf = zipfile.ZipFile(ssp)
    assert {"SystemStructure.ssd", "resources/FingerPlant.fmu", "resources/FatController.fmu",
            "resources/plant.ssv", "resources/controller.ssv"} <= set(zf.namelist())
    ssd = ET.fromstring(zf.read("SystemStructure.ssd"))
    conns = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
              c.get("endConnector")) for c in ssd.iter(f"{SSD}Connection")}
    assert conns == set(CONNECTIONS) and len(conns) == 7
    exp = ssd.find(f"{SSD}DefaultExperiment")
    assert (float(exp.get("startTime")), float(exp.get("stopTime"))) == (0.0, 0.6)
    base = next(e for e in exp.iter() if e.tag.endswith("FixedStepAlgorithm"))
    assert float(base.get("baseStepSize")) == 1e-3

    def values(member):
        out = {}
        for p in ET.fromstring(zf.read(member)).iter(f"{SSV}Parameter"):
            v = next(iter(p))
            out[p.get("name")] = float(v.get("value")) if v.tag == f"{SSV}Real" else int(v.get("value"))
        return out

    assert values("resources/plant.ssv") == env_parameters(s)
    reals, ints = start_values(s)
    ctl = values("resources/controller.ssv")
    assert {k: v for k, v in ctl.items() if k in REALS} == {k: v for k, v in reals.items()
                                                              if np.isfinite(v)}
    assert {k: v for k, v in ctl.items() if k in INTEGERS} == ints


def test_libcosim_equals_fatcosim_jacobi(plant_fmu, tmp_path):
    """libcosim runs the SSP as a Jacobi master: f_e at every 1 ms sample of Sec. 4.1 (k_e =
    10 kN/m) equals `fatcosim run --set run.coupling=jacobi` to 1e-9 N. What is left is rounding:
    libcosim counts time in integer nanoseconds (t_k = k 10^6 ns / 10^9), fatcosim as t0 + k h,
    1 ulp apart at 86 of the 600 points (see the next test and docs/export.md)."""
    s = _scenario("4.1_ke10k", plant_fmu)
    t, f_e = _libcosim_f_e(write_ssp(s, tmp_path / "case.ssp"), s.run.n_steps)
    ref = run_scenario(_scenario("4.1_ke10k", plant_fmu, "run.coupling=jacobi"))
    assert ref.metrics["status"] == "complete"
    np.testing.assert_allclose(t, ref.columns["time"], rtol=0, atol=1e-15)
    assert np.max(np.abs(ref.columns["f_e"])) > 20  # in contact, tracking ~25 N
    np.testing.assert_allclose(f_e, ref.columns["f_e"], rtol=0, atol=1e-9)
    seq = run_scenario(s)  # and it is the Jacobi loop, not the sequential one
    assert np.max(np.abs(f_e - seq.columns["f_e"])) > 1e-3


def test_ecos_equals_fatcosim_jacobi(plant_fmu, tmp_path, monkeypatch):
    """ecos (ecospy, another C++ fixed-step master) runs the same SSP with the scenario's
    parameter set and is Jacobi too: 1e-9 N at every sample of 4.1_ke10k. Without the set
    it runs the plant's own wall (k_e = 40 kN/m), which the first assertion rules out. ecos
    unpacks the SSP into an ``ecos_ssp_*`` folder of the temporary directory and leaves it
    there: TMPDIR is this test's own folder, so no run of the suite leaves one in /tmp."""
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    try:
        from ecospy import EcosSimulation
    except ImportError as exc:
        pytest.skip(f"ecospy is not installed ({exc})")
    except OSError as exc:  # its library needs Debian's libtbb12 (.ci/run installs it)
        pytest.skip(f"ecospy cannot load its library: {exc}")
    from fatcosim.export.ssp import PARAMETER_SET

    s = _scenario("4.1_ke10k", plant_fmu)
    ssp = write_ssp(s, tmp_path / "case.ssp")
    sim = EcosSimulation(step_size=s.run.step, ssp_path=str(ssp))
    try:
        sim.init(parameter_set=PARAMETER_SET)
        assert sim.get_real("plant::k_e") == 10000.0
        assert sim.get_real("controller::k_e_guess") == s.controller.k_e_guess
        f_e = [sim.get_real("plant::f_e")]
        for _ in range(s.run.n_steps):
            sim.step()
            f_e.append(sim.get_real("plant::f_e"))
        sim.terminate()
    finally:
        sim.free()
    ref = run_scenario(_scenario("4.1_ke10k", plant_fmu, "run.coupling=jacobi"))
    np.testing.assert_allclose(f_e, ref.columns["f_e"], rtol=0, atol=1e-9)
    assert list(tmp_path.glob("ecos_ssp_*"))  # where ecos unpacked it: not /tmp


def test_libcosim_on_4_1_ke40k_is_a_jacobi_loop_on_a_nanosecond_grid(plant_fmu, tmp_path):
    """On 4.1 with k_e = 40 kN/m libcosim and fatcosim's Jacobi run differ by up to some 0.03 N:
    the experiment that changes one thing, the plant's communication times, removes it. A Jacobi
    loop over fmpy with libcosim's times (t_k = k h_ns / 10^9, h_k = t_(k+1) - t_k) equals
    libcosim to the bit; with fatcosim's (t0 + k h) it equals fatcosim's run (test_coupling). The
    one-sample delay makes this loop nearly unstable (max |e_f| 93 N), and it grows the 1-ulp
    time differences at 86 of 600 points to centinewtons."""
    s = _scenario("4.1_ke40k", plant_fmu)
    t, f_e = _libcosim_f_e(write_ssp(s, tmp_path / "case.ssp"), s.run.n_steps)
    hn = round(s.run.step * 1e9)
    ns_grid = fmpy_jacobi(s, lambda n: ((n * hn) / 1e9, ((n + 1) * hn) / 1e9 - (n * hn) / 1e9))
    np.testing.assert_array_equal(f_e, ns_grid)
    ref = run_scenario(_scenario("4.1_ke40k", plant_fmu, "run.coupling=jacobi"))
    gap = np.max(np.abs(f_e - ref.columns["f_e"]))
    assert 1e-9 < gap < 1.0  # measured 0.032 N: rounding grown by the loop, not another loop
    assert sum((n * hn) / 1e9 != n * s.run.step for n in range(s.run.n_steps)) > 0


def test_ssp_cannot_carry_a_mapped_foreign_plant(tmp_path, capsys):
    """The PythonFMU example plant is mapped ([plant.variables]: degrees, other names): the SSP
    connects the contract's names as they are, so the export refuses it, naming the field."""
    example = ROOT / "scenarios" / "examples" / "4.1_ke40k_pythonfmu.toml"
    s = load_scenario(example)
    assert s.plant.variables or s.plant.parameter_names
    with pytest.raises(ExportError, match=r"plant\.(variables|parameter_names)"):
        plant_parameters(s)
    out = tmp_path / "case.ssp"
    assert main(["export", "ssp", str(example), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "plant." in err and "cannot be carried" in err and len(err.splitlines()) == 1
    assert not out.exists()
    mapped = dataclasses.replace(load_scenario(PAPER / "4.1_ke40k.toml"), plant=dataclasses.replace(
        s.plant, parameter_names={}, variables={"f_e": PlantVariable("F", -1.0, 0.0)}))
    with pytest.raises(ExportError, match=r"plant\.variables"):
        plant_parameters(mapped)
