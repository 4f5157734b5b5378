"""fmpy's container FMU (``fmpy.container_fmu``) of the plant and the exported controller FMU,
built by scripts/fmucontainer_trial.py and run by ``fmpy.simulate_fmu``, against fatcosim's loop
with ``run.coupling = "jacobi"`` (docs/export.md, "fmpy's container FMU")."""

from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from fatcosim.engine.master import run_scenario
from fatcosim.export.controller import build_controller_fmu
from fatcosim.plant.environment import env_parameters
from fatcosim.scenario.schema import load_scenario
from jacobi_loop import fmpy_jacobi

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper"


def _trial():
    """scripts/fmucontainer_trial.py as a module (it holds the container build and fmpy's fix)."""
    spec = importlib.util.spec_from_file_location(
        "fmucontainer_trial", ROOT / "scripts" / "fmucontainer_trial.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _scenario(name, plant_fmu, *sets):
    s = load_scenario(PAPER / f"{name}.toml", list(sets))
    return dataclasses.replace(s, plant=dataclasses.replace(s.plant, fmu=str(plant_fmu)))


@pytest.fixture(scope="module")
def container_fmpy():
    """fmpy's container package, skipped where this fmpy has none or no binary for here."""
    import platform
    import sys

    try:
        import fmpy.container_fmu as cf
        import fmpy.container_fmu.cli  # noqa: F401  (create_container_fmu)
    except ImportError as exc:  # an fmpy without the container package (pyproject allows 0.3.20)
        pytest.skip(f"this fmpy has no fmpy.container_fmu ({exc})")
    if not (sys.platform.startswith("linux") and platform.machine() == "x86_64"):
        pytest.skip(f"the test runs the container's x86_64-linux binary, not on {sys.platform}")
    binary = Path(cf.__file__).parent / "binaries" / "x86_64-linux" / "container_fmu.so"
    if not binary.is_file():
        pytest.skip(f"fmpy ships no container binary for this platform ({binary})")
    return cf


def _container_f_e(s, plant_fmu, tmp_path) -> np.ndarray:
    """f_e at every communication point of the container FMU of ``s``'s plant and controller,
    run by fmpy.simulate_fmu (parallelDoStep = false), the wall profiles as container parameters."""
    from fmpy import simulate_fmu

    ctl = build_controller_fmu(s, tmp_path / "FatController.fmu")
    loop = _trial().build_container(Path(plant_fmu), ctl, tmp_path / "Loop.fmu", s.run.step,
                                    s.run.stop_time, False, env_parameters(s))
    r = simulate_fmu(str(loop), stop_time=s.run.stop_time, output_interval=s.run.step,
                     output=["f_e"])
    return np.asarray(r["f_e"])


def test_container_equals_fatcosim_jacobi_on_4_1_ke10k(container_fmpy, plant_fmu, tmp_path):
    """With parallelDoStep = false the container is a Jacobi master: f_e at every 1 ms sample of
    Sec. 4.1 (k_e = 10 kN/m, its Jacobi loop benign) equals ``run.coupling = "jacobi"`` (measured
    3.4e-13 N; 1e-9 N as for libcosim and ecos, tests/test_ssp.py). The container steps the plant
    with h, fatcosim with t_(n+1) - t_n (ulps apart, next test); this loop keeps that at 1e-13 N."""
    s = _scenario("4.1_ke10k", plant_fmu)
    f_e = _container_f_e(s, plant_fmu, tmp_path)
    ref = run_scenario(_scenario("4.1_ke10k", plant_fmu, "run.coupling=jacobi"))
    assert len(f_e) == s.run.n_steps + 1
    np.testing.assert_allclose(f_e, ref.columns["f_e"], rtol=0, atol=1e-9)
    # and it is not the sequential loop (one sample of delay changes the force by newtons)
    seq = run_scenario(_scenario("4.1_ke10k", plant_fmu))
    assert np.max(np.abs(f_e - np.asarray(seq.columns["f_e"]))) > 1e-3


def test_container_on_4_1_ke40k_steps_the_plant_with_h(container_fmpy, plant_fmu, tmp_path):
    """On 4.1 with k_e = 40 kN/m the container and fatcosim's Jacobi run differ by some 0.1 N. The
    experiment that changes one thing, the plant's step size, removes it: a Jacobi loop over fmpy
    stepping the plant by doStep(n h, h) equals the container to the bit; with fatcosim's
    doStep(n h, (n+1) h - n h) (ulps off h at 592 of the 600 steps) it equals fatcosim's run
    (tests/test_coupling.py). This nearly unstable loop (max |e_f| 93 N) grows those ulps."""
    s = _scenario("4.1_ke40k", plant_fmu)
    f_e = _container_f_e(s, plant_fmu, tmp_path)
    h = s.run.step
    np.testing.assert_array_equal(f_e, fmpy_jacobi(s, lambda n: (n * h, h)))
    ref = np.asarray(run_scenario(_scenario("4.1_ke40k", plant_fmu, "run.coupling=jacobi"))
                     .columns["f_e"])
    np.testing.assert_allclose(fmpy_jacobi(s, lambda n: (n * h, (n + 1) * h - n * h)), ref,
                               rtol=0, atol=1e-12)
    gap = np.max(np.abs(f_e - ref))
    assert 1e-9 < gap < 1.0  # measured 0.096 N: rounding grown by the loop, not another loop
    assert sum((n + 1) * h - n * h != h for n in range(s.run.n_steps)) > 0
