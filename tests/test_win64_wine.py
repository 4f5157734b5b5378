"""The win64 DLL of `fatcosim build --platform all`, run where it is built (issue 23, item 11).

A small harness (tests/step_harness.c) is compiled twice, natively and with mingw-w64, and steps
the FMU's linux64 library and its win64 DLL (under Debian's wine) through the same 0.5 s of
piecewise-constant torques, pressing the tip into the default wall. The outputs are printed as
hex floats, so the comparison is exact.

Measured here (Debian 12, wine 8.0, mingw-w64 gcc 12): not bit-identical. The first difference
is at t = 0.031 s, in dq1 and dq2, about 10 ms after contact begins; over the 500 steps the
largest is 1.3e-15 rad in q, 1.1e-12 rad/s in dq and 8e-13 N in f_e (the test prints the run's
figures; an earlier manual check without contact found the joint states bit-identical). Where the
first bit comes from is not established: the plant's arithmetic is IEEE double, and the two
binaries call different C runtimes for sin, cos, atan2 and sqrt (glibc; the mingw-w64 runtime);
that is a candidate, not tested. The test bounds the difference per output by REL_TOL of that
output's largest magnitude over the run: rounding differences that stay rounding pass, and a
DLL that computes something else (a wrong parameter, a different model) fails by orders of
magnitude.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fatcosim.plant.build import build_fmu, fmi_headers_dir, mingw_compiler

HERE = Path(__file__).resolve().parent
OUTPUTS = ("q1", "q2", "dq1", "dq2", "x", "y", "f_e")
N_STEPS = 500  # 0.5 s at 1 ms
#: Relative bound beyond which the two binaries disagree by more than one platform's libm
#: rounding can explain (see the module docstring).
REL_TOL = 1e-12


def _wine() -> str | None:
    for name in ("wine64", "wine"):
        path = shutil.which(name)
        if path:
            return path
    if Path("/usr/lib/wine/wine64").is_file():
        return "/usr/lib/wine/wine64"
    return None


pytestmark = [
    pytest.mark.skipif(mingw_compiler() is None,
                       reason="the mingw-w64 cross compiler is not installed (apt-get install "
                              "gcc-mingw-w64-x86-64; .ci/run installs it)"),
    pytest.mark.skipif(_wine() is None,
                       reason="wine is not installed (apt-get install wine64; .ci/run installs it)"),
]


def _run(cmd, env=None, timeout=600) -> str:
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
    assert r.returncode == 0, f"{cmd[0]} exited {r.returncode}: {r.stderr[-2000:]}"
    return r.stdout


def _parse(text: str) -> np.ndarray:
    rows = [[float.fromhex(v) for v in line.split()] for line in text.splitlines() if line.strip()]
    return np.array(rows)


@pytest.fixture(scope="module")
def both_runs(tmp_path_factory):
    from fmpy import read_model_description

    tmp = tmp_path_factory.mktemp("win64")
    fmu = build_fmu(tmp / "FingerPlant.fmu", force=True, platform="all")
    unpacked = tmp / "fmu"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unpacked)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    args = [md.guid, (unpacked / "resources").as_uri(), str(N_STEPS), str(vr["tau1"]), str(vr["tau2"])]
    args += [str(vr[name]) for name in OUTPUTS]
    headers = str(fmi_headers_dir())
    src = str(HERE / "step_harness.c")
    native = tmp / "step_harness"
    _run([os.environ.get("CC", "gcc"), "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-I", headers,
          src, "-o", str(native), "-ldl"])
    exe = tmp / "step_harness.exe"
    _run([mingw_compiler(), "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-I", headers, src,
          "-o", str(exe), "-static-libgcc"])
    linux = _parse(_run([str(native), str(unpacked / "binaries" / "linux64" / "FingerPlant.so"), *args]))
    env = dict(os.environ, WINEPREFIX=str(tmp / "wineprefix"), WINEDEBUG="-all", WINEDLLOVERRIDES="mscoree,mshtml=")
    dll = "Z:" + str(unpacked / "binaries" / "win64" / "FingerPlant.dll").replace("/", "\\")
    win = _parse(_run([_wine(), str(exe), dll, *args], env=env))
    return linux, win


def test_the_run_presses_the_wall(both_runs):
    linux, _ = both_runs
    f_e = linux[:, 1 + OUTPUTS.index("f_e")]
    assert linux.shape == (N_STEPS, 1 + len(OUTPUTS))
    assert np.all(np.isfinite(linux))
    assert f_e.max() > 1.0 and (f_e > 0).sum() > 100  # in contact for most of the run


def test_win64_dll_under_wine_matches_linux64(both_runs):
    linux, win = both_runs
    assert win.shape == linux.shape
    assert np.array_equal(win[:, 0], linux[:, 0])  # the same time grid
    diff = np.abs(win - linux)[:, 1:]
    scale = np.abs(linux[:, 1:]).max(axis=0)  # each output's largest magnitude over the run
    worst = {name: float(diff[:, i].max()) for i, name in enumerate(OUTPUTS)}
    differs = np.flatnonzero(diff.any(axis=1))
    first = (f"first difference at t = {linux[differs[0], 0]:.3f} s in "
             f"{[OUTPUTS[i] for i in np.flatnonzero(diff[differs[0]])]}" if differs.size else "none")
    print(f"max |win64 - linux64| per output over {N_STEPS} steps: {worst}; "
          f"bit-identical: {not differs.size}; {first}")
    rel = float((diff / scale).max())
    assert rel <= REL_TOL, f"the win64 DLL departs from linux64 by {rel:.3g} of the outputs' range: {worst}"
