"""The fast controller (control/fast.py and its C kernel) against the reference FATController.

Two checks per paper scenario, on the measurement sequence of its closed-loop run
replayed into both controllers (so that both see the same inputs at every sample):

- **agreement**: every output (torques and every attribute the master records) agrees
  with the reference to 1e-12 of that signal's largest magnitude over the run (for the
  backward difference xr_ddot, of xr_dot / h: the magnitude of what it is computed from);
- **exactness**: the reference given the kernel's two roundings through its own ``dot`` and
  ``hypot`` parameters (numpy hands its dot products to BLAS, which sums in its own order;
  CPython's math.hypot is not libm's) agrees with the kernel bit for bit. So any slip in transcribing an
  equation shows as a difference here, however small.

The paper-gain scenarios (600,000 steps at 1 us; paper-gains/ and paper-gains-TF1/) are cut
to 0.1 s: free flight, the contact at about 0.079 s and 21,000 samples of contact with the
force ramp. The examples with issue 15's profile terms (a chirp f_d, a jump in k_e, a
scanned wall from a file) run in full.
"""

from __future__ import annotations

import ctypes
import dataclasses
import ctypes.util
import functools
import shutil
from pathlib import Path

import numpy as np
import pytest

from fatcosim import native
from fatcosim.control import fast
from fatcosim.control.controller import FATController
from fatcosim.control.fast import FastFATController
from fatcosim.control.laws import LAWS
from fatcosim.engine.master import make_controller, run_scenario
from fatcosim.plant.fmu import CONTRACT_OUTPUTS
from fatcosim.scenario.profiles import Chirp, Profile, Sine
from fatcosim.scenario.schema import ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[1]
PAPER = sorted((ROOT / "scenarios/paper").glob("*.toml"))
PAPER_GAINS = sorted((ROOT / "scenarios/paper-gains").glob("*.toml")) + sorted(
    (ROOT / "scenarios/paper-gains-TF1").glob("*.toml"))
#: The examples with the profile terms of issue 15 (a chirp f_d, a stiffness jump, a scanned wall).
EXAMPLES = [ROOT / "scenarios/examples" / f for f in ("fd_chirp.toml", "ke_drop_0.3s.toml", "scanned_wall.toml")]
PAPER_GAINS_STOP = 0.1
#: Everything a sample produces that the master reads or records.
SIGNALS = ("x_d", "y_d", "f_d", "e_f", "xr_dot", "yr_dot", "xr_ddot", "yr_ddot", "z_x", "z_y",
           "omega_sum", "fx", "fy")
AGREEMENT = 1e-12


def _scenario(path: Path, implementation: str = "fast"):
    overrides = [f'controller.implementation = "{implementation}"']
    if path.parent.name.startswith("paper-gains"):
        overrides.append(f"run.stop_time = {PAPER_GAINS_STOP}")
    return load_scenario(path, overrides)


def _make(cls, s):
    r = s.references
    if cls is FastFATController:
        return cls(s.controller, r.x_d, r.y_d, r.f_d, s.run.step, kernel=native.fat_kernel)
    return cls(s.controller, r.x_d, r.y_d, r.f_d, s.run.step)


def _replay(ctl, times, meas) -> dict[str, np.ndarray]:
    """Feed a measurement sequence to a controller; every output of every sample."""
    out = {k: [] for k in ("tau1", "tau2", *SIGNALS, "w_norm", "w6_norm", "contact")}
    step, w = ctl.step, ctl.weights
    for t, m in zip(times, meas):
        tau1, tau2 = step(t, m)
        out["tau1"].append(tau1)
        out["tau2"].append(tau2)
        for k in SIGNALS:
            out[k].append(getattr(ctl, k))
        out["w_norm"].append(w.norm())
        out["w6_norm"].append(w.stiffness_norm())
        out["contact"].append(float(ctl.contact))
    return {k: np.array(v) for k, v in out.items()}


def _trace(s):
    cols = run_scenario(s).columns
    return cols["time"].tolist(), list(zip(*(cols[n].tolist() for n in CONTRACT_OUTPUTS)))


def _libm_hypot():
    lib = ctypes.CDLL(ctypes.util.find_library("m"))
    f = lib.hypot
    f.argtypes, f.restype = [ctypes.c_double] * 2, ctypes.c_double
    return lambda a, b: f(a, b)


def _seqdot(a, b) -> float:
    """a . b summed in index order, as the kernel's loops sum."""
    acc = 0.0
    for x, y in zip(np.ravel(a).tolist(), np.ravel(b).tolist()):
        acc += x * y
    return acc


#: The kernel's two roundings, for the reference's ``dot`` and ``hypot`` (FATController): its sums
#: in index order (numpy hands its dot products to BLAS, which sums in its own order) and libm's
#: hypot (CPython's math.hypot is its own). Only these reductions are supplied: the weights'
#: arithmetic is the reference's own code.
KERNEL_ROUNDING = {"dot": _seqdot, "hypot": _libm_hypot()}


def _reference(s, rounding=None):
    """The reference controller of a scenario, rounding as numpy/CPython do or as ``rounding``."""
    r = s.references
    return FATController(s.controller, r.x_d, r.y_d, r.f_d, s.run.step, **(rounding or {}))


@pytest.mark.parametrize("path", PAPER + EXAMPLES + [pytest.param(p, marks=pytest.mark.slow) for p in PAPER_GAINS],
                         ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_fast_agrees_with_the_reference(path):
    s = _scenario(path)
    times, meas = _trace(s)
    got = _replay(_make(FastFATController, s), times, meas)
    want = _replay(_make(FATController, s), times, meas)
    assert want["contact"].any(), "the run never reaches contact: the check would miss the weights"
    for k, w in want.items():
        scale = np.max(np.abs(w))
        if k == "xr_ddot":
            # a backward difference (xr_dot - xr_dot_prev) / h: an ulp of xr_dot, in the reference
            # as much as here, is ulp / h in xr_ddot, so its scale is that of xr_dot / h
            scale = max(scale, np.max(np.abs(want["xr_dot"])) / s.run.step)
        err = np.max(np.abs(got[k] - w))
        assert err <= AGREEMENT * scale, f"{k}: max difference {err:.3g}, scale {scale:.3g}"
    exact = _replay(_reference(s, KERNEL_ROUNDING), times, meas)
    for k, w in exact.items():
        assert np.array_equal(got[k], w), f"{k}: {np.max(np.abs(got[k] - w)):.3g} with the kernel's rounding"


@pytest.mark.parametrize("path", PAPER, ids=lambda p: p.stem)
def test_closed_loop_is_bit_identical_with_the_kernels_rounding(path, monkeypatch):
    """In closed loop the plant feeds every ulp back; with the reference rounding like the
    kernel, whole runs (every recorded column) are identical."""
    fast_run = run_scenario(_scenario(path, "fast"))
    ref = _scenario(path, "reference")
    assert ref.controller.law == "fat"
    monkeypatch.setitem(LAWS, "fat", functools.partial(FATController, **KERNEL_ROUNDING))
    ref_run = run_scenario(ref)
    assert fast_run.metrics["steps"] == ref_run.metrics["steps"]
    for k, v in ref_run.columns.items():
        np.testing.assert_array_equal(fast_run.columns[k], v, err_msg=k)


def test_make_controller_dispatches_on_the_implementation():
    s = load_scenario(PAPER[0])
    assert s.controller.implementation == "fast"
    assert type(make_controller(s).law) is FastFATController
    ref = load_scenario(PAPER[0], ['controller.implementation = "reference"'])
    assert type(make_controller(ref).law) is FATController
    b0 = load_scenario(PAPER[0], ['controller.law = "impedance"'])
    law = make_controller(b0).law  # B0 is FAT with every Q^-1 = 0: on the kernel too
    assert type(law) is FastFATController and law.config.adaptation.Q1 == 0.0
    with pytest.raises(ScenarioError, match="controller.implementation: must be one of 'fast', 'reference'"):
        load_scenario(PAPER[0], ['controller.implementation = "numba"'])


def test_drop_in_attributes():
    """Before and after contact, the fast controller answers what the reference answers."""
    s = load_scenario(PAPER[0])
    a, b = _make(FATController, s), _make(FastFATController, s)
    m = [0.5, -1.4, 0.0, 0.0, 0.036, 0.027, 0.0, 0.0, 0.0]
    for ctl in (a, b):
        ctl.step(0.05, m)
    assert (b.phase, b.t_contact, b.contact) == (a.phase, a.t_contact, a.contact) == ("free", None, False)
    assert b.omegas == a.omegas
    m[8] = 2.0
    for ctl in (a, b):
        ctl.step(0.051, m)
        ctl.step(0.052, m)
    assert (b.phase, b.t_contact, b.contact) == (a.phase, a.t_contact, a.contact) == ("contact", 0.051, True)
    assert b.h == a.h and (b.l1, b.l2) == (a.l1, a.l2)
    assert set(b.omegas) == set(a.omegas)
    for k in a.omegas:
        assert b.omegas[k] == pytest.approx(a.omegas[k], rel=1e-13, abs=1e-300)
    wa, wb = a.weights.as_dict(), b.weights.as_dict()
    assert set(wa) == set(wb)
    for k in wa:
        np.testing.assert_allclose(wb[k], wa[k], rtol=1e-13, atol=0)
    assert b.weights.norms() == pytest.approx(a.weights.norms(), rel=1e-13)
    assert b.weights.norm() == pytest.approx(a.weights.norm(), rel=1e-14)
    # weights.W is a view of the kernel's memory, not a copy
    assert np.shares_memory(b.weights.W, b._keep[0])


def test_measurement_forms_give_the_same_sample():
    """A list of 9 or 11 values (with the plant's x_e, k_e), a tuple, a numpy array, a ctypes array."""
    s = load_scenario(PAPER[0])
    m9 = [0.5, -1.4, 0.1, -0.2, 0.039, 0.027, 0.01, 0.02, 3.0]
    forms = [m9, tuple(m9), m9 + [0.04, 40000.0], np.array(m9), (ctypes.c_double * 11)(*m9, 0.04, 4e4),
             [np.float64(v) for v in m9]]
    results = []
    for m in forms:
        ctl = _make(FastFATController, s)
        results.append((ctl.step(0.1, m), ctl.e_f, ctl.weights.norm()))
    assert all(r == results[0] for r in results)
    ctl = _make(FastFATController, s)
    assert ctl.step(0.1, m9 + [0.0] * 20) == results[0][0]  # longer than the struct's buffer
    with pytest.raises(IndexError, match="a measurement has 9 values"):
        ctl.step(0.1, m9[:5])


class _Wrapped:
    """A profile of a kind the kernel does not know: evaluated in Python and handed over."""

    def __init__(self, p):
        self.p = p

    def eval(self, t):
        return self.p.eval(t)


def test_unknown_profile_kinds_are_evaluated_in_python():
    s = load_scenario(PAPER[0])
    r = s.references
    times, meas = _trace(s)
    refs = [_Wrapped(r.x_d), _Wrapped(r.y_d), _Wrapped(r.f_d)]
    b = FastFATController(s.controller, *refs, s.run.step, kernel=native.fat_kernel)
    assert [k for k, _ in b._given] == [0, 3, 6]
    got = _replay(b, times, meas)
    by_kernel = _replay(_make(FastFATController, s), times, meas)
    for k in got:
        assert np.array_equal(got[k], by_kernel[k]), k


class _FlatTable(Profile):
    """A Profile whose table is replaced by its own arithmetic (a constant 1): another class,
    so the kernel does not evaluate it itself."""

    def _segment(self, t):
        return 1.0, 0.0, 0.0


def _as(cls, p):
    """Profile ``p`` as an instance of ``cls`` with the same fields."""
    return cls(**{f.name: getattr(p, f.name) for f in dataclasses.fields(p) if f.init})


def test_profile_subclass_arithmetic_reaches_the_run():
    """An experiment that gives a profile its own arithmetic (a subclass, as
    tests/test_reproduction.py does) is evaluated in Python, so the fast controller sees it as
    the reference does."""
    s = load_scenario(PAPER[0])
    r = s.references
    assert [k for k, _ in _make(FastFATController, s)._given] == []
    ctl = FastFATController(s.controller, r.x_d, _as(_FlatTable, r.y_d), _as(_FlatTable, r.f_d),
                            s.run.step, kernel=native.fat_kernel)
    assert [k for k, _ in ctl._given] == [3, 6]  # y_d and f_d are Profiles, x_d is a Quintic
    ref = FATController(s.controller, r.x_d, _as(_FlatTable, r.y_d), _as(_FlatTable, r.f_d),
                        s.run.step)
    m = [0.5, -1.4, 0.0, 0.0, 0.039, 0.027, 0.0, 0.0, 5.0]
    assert ctl.step(0.1, m) == ref.step(0.1, m)  # the same arithmetic, to the bit
    assert ctl.f_d == 1.0 and ctl.y_d == _as(_FlatTable, r.y_d).eval(0.1)[0]
    assert ctl.y_d != r.y_d.eval(0.1)[0]  # the table's own value is not what was used


def _f_d_profiles():
    rng = np.random.default_rng(7)
    tt = np.cumsum(rng.uniform(1e-4, 5e-3, 200))
    tt[50] = tt[49]  # a jump: two rows at one time
    table = tuple(zip(tt.tolist(), rng.uniform(0, 30, 200).tolist()))
    return tt, [
        Profile(table=table, offset=0.5, amplitude=2.0, period=0.3, phase=0.01, start=0.2),
        Profile(table=table, interpolation="pchip", sines=(Sine(1.5, 0.07, 0.002), Sine(-0.5, 0.011)),
                chirp=Chirp(3.0, 2.0, 40.0, 0.13)),
        Profile(table=table[:2], chirp=Chirp(1.0, 5.0, -3.0, -0.05)),
        Profile(offset=4.0),
    ]


@pytest.mark.parametrize("k", range(4), ids=["linear+sine", "pchip+sines+chirp", "two rows+chirp", "offset"])
def test_profiles_in_any_time_order(k):
    """The kernel's profiles against Profile.eval: a 200-row table with a jump, linear or pchip,
    sines and a chirp, sampled forwards, backwards, at random and on the rows (the cursor),
    give exactly Profile.eval's f_d and e_f = f_e - f_d."""
    tt, profiles = _f_d_profiles()
    f_d = profiles[k]
    s = load_scenario(PAPER[0])
    r = s.references
    ctl = FastFATController(s.controller, r.x_d, r.y_d, f_d, s.run.step, kernel=native.fat_kernel)
    assert ctl._given == []  # evaluated by the kernel
    m = [0.5, -1.4, 0.0, 0.0, 0.039, 0.027, 0.0, 0.0, 5.0]
    rng = np.random.default_rng(k)
    samples = np.concatenate([np.linspace(-0.1, tt[-1] + 0.1, 500), np.linspace(tt[-1] + 0.1, -0.1, 500),
                              rng.uniform(-0.1, tt[-1] + 0.1, 500), tt, tt[::-1]])
    for t in samples.tolist():
        ctl.step(t, m)
        assert ctl.f_d == f_d.eval(t)[0] and ctl.e_f == 5.0 - f_d.eval(t)[0], t


def test_profile_derivatives_reach_the_kernel():
    """fd_dot enters Omega5 = (-b_d fd_dot - k_d f_d) / k'_e; the curvature of x_d enters xr_ddot
    in free space: both as the reference computes them, to the bit."""
    tt, profiles = _f_d_profiles()
    s = load_scenario(PAPER[0])
    r = s.references
    x_d = profiles[1]
    a = FATController(s.controller, x_d, r.y_d, profiles[1], s.run.step)
    b = FastFATController(s.controller, x_d, r.y_d, profiles[1], s.run.step, kernel=native.fat_kernel)
    m = [0.5, -1.4, 0.0, 0.0, 0.039, 0.027, 0.0, 0.0, 0.0]
    for t in np.linspace(0.0, tt[-1], 300).tolist():  # free space: xr_ddot from x_d''
        a.step(t, m), b.step(t, m)
        assert (b.xr_dot, b.xr_ddot) == (a.xr_dot, a.xr_ddot)
    m[8] = 3.0
    for t in np.linspace(tt[-1], 0.0, 300).tolist():  # contact: Omega5 from f_d, fd_dot
        a.step(t, m), b.step(t, m)
        assert b.omegas["Omega5"] == a.omegas["Omega5"]


KERNEL = native.library("fat_kernel")


def test_kernel_builds_from_the_sources_with_strict_flags(tmp_path):
    out = KERNEL.build(tmp_path / "k.so")
    lib = ctypes.CDLL(str(out))
    lib.fat_layout.argtypes, lib.fat_layout.restype = [ctypes.c_char_p], ctypes.c_long
    assert lib.fat_layout(b"sizeof") == ctypes.sizeof(FastFATController)
    assert lib.fat_layout(b"no_such_field") == -1
    with pytest.raises(AttributeError):
        lib.table_segment  # internal functions are hidden
    assert "-Werror" in KERNEL.cflags and "-ffp-contract=off" in KERNEL.cflags


def _copy_of_kernel(tmp_path, monkeypatch):
    src = tmp_path / "fast_kernel"
    shutil.copytree(KERNEL.folder, src)
    monkeypatch.setattr(KERNEL, "folder", src)
    return src


def test_kernel_file_is_named_by_its_sources(tmp_path, monkeypatch):
    src = _copy_of_kernel(tmp_path, monkeypatch)
    before = KERNEL.path(tmp_path)
    (src / "fat_kernel.c").write_text((src / "fat_kernel.c").read_text() + "\n/* edited */\n")
    after = KERNEL.path(tmp_path)
    assert before != after and before.parent == after.parent == tmp_path
    assert KERNEL.ensure(tmp_path) == after and after.is_file()
    assert not list(tmp_path.glob(".*.part"))


def test_broken_source_is_a_build_error_naming_the_line(tmp_path, monkeypatch):
    src = _copy_of_kernel(tmp_path, monkeypatch)
    (src / "fat_kernel.c").write_text((src / "fat_kernel.c").read_text() + "\nint broken(void) { return x; }\n")
    with pytest.raises(native.NativeBuildError, match="compiling the controller kernel failed") as e:
        KERNEL.build(tmp_path / "k.so")
    assert "fat_kernel.c" in e.value.stderr and "undeclared" in e.value.stderr
    assert not (tmp_path / "k.so").exists() and not list(tmp_path.glob(".*.part"))


def test_the_control_layer_compiles_nothing_itself():
    """control/fast.py binds the kernel native.py builds: importing it and the laws does not
    import fatcosim.native, and a controller given no kernel says where one comes from."""
    import subprocess
    import sys
    code = ("import sys, fatcosim.control.fast, fatcosim.control.laws\n"
            "print('fatcosim.native' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    s = load_scenario(PAPER[0])
    r = s.references
    with pytest.raises(fast.KernelUnavailable, match="no C kernel given .*fatcosim.native.fat_kernel"):
        FastFATController(s.controller, r.x_d, r.y_d, r.f_d, s.run.step)


def test_without_a_compiler_the_reference_runs_with_a_warning(tmp_path, monkeypatch):
    monkeypatch.setattr(native, "_fat_step", None)
    monkeypatch.setenv("FATCOSIM_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("CC", "no-such-compiler")
    s = load_scenario(PAPER[0])
    with pytest.warns(RuntimeWarning, match="C compiler 'no-such-compiler' not found.*reference controller"):
        ctl = make_controller(s)
    assert type(ctl.law) is FATController
