"""Where a closed-loop step goes: the master's loop built up one piece at a time.

Run: nice python benchmarks/bench_loop_split.py [--steps N] [--repeat R]

Line profilers time each line with a wall clock and add their own overhead to every
line; on a shared machine that is noise. This measures instead the process CPU time of
eight loops over the same N steps of paper/4.1_ke40k (h = 1 ms), each one the previous
plus one piece of engine/master.py's loop body (copied here, in its order), best of R.
The difference between neighbours is the cost of that piece. Done for the reference and
the fast controller. The loops are copies for measuring; the master is not changed.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from array import array
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from fatcosim.engine.master import make_controller  # noqa: E402
from fatcosim.plant.build import ensure_fmu  # noqa: E402
from fatcosim.plant.fmu import FMUPlant  # noqa: E402
from fatcosim.plant.environment import env_parameters  # noqa: E402
from fatcosim.scenario.schema import load_scenario  # noqa: E402

PIECES = (
    "plant.step (the wrapper: SetReal, DoStep, GetReal, status checks)",
    "m = y[:] (outputs to a list)",
    "ctl.step(t, m)",
    "output checks (finite sum, |f_e|)",
    "command checks (finite, |tau|, position error)",
    "weight norms (weights.norm(), stiffness_norm())",
    "recording (27 columns, 12 controller attributes)",
    "bookkeeping (n_done, reason, progress, n == N)",
)


def loop(s, fmu_path, level: int) -> float:
    """CPU seconds of N steps of the master's loop body cut after piece ``level`` (1-based)."""
    run = s.run
    h, t0, N = run.step, run.start_time, run.n_steps
    ctl = make_controller(s)
    plant = FMUPlant(fmu_path, s.plant.parameters, environment=env_parameters(s))
    rec = array("d")
    append_row = rec.extend
    max_f, max_tau, max_pos = run.max_force, run.max_torque, run.max_position_error
    ix_e, ik_e = 9, 10
    stride, progress, reason, n_done = max(1, N // 100), None, None, 0
    try:
        y = plant.initialize(t0, t0 + N * h)
        weights = ctl.weights
        step, pstep = ctl.step, plant.step
        tau1, tau2 = 0.0058, 0.0035
        c0 = time.process_time()
        for n in range(N):
            t = t0 + n * h
            if level >= 2:
                m = y[:]
            if level >= 3:
                tau1, tau2 = step(t, m)
            if level >= 4:
                if not math.isfinite(sum(m)):
                    reason = "x"
                elif abs(m[8]) > max_f:
                    reason = "x"
            if level >= 5:
                if not (math.isfinite(tau1) and math.isfinite(tau2)):
                    reason = "x"
                elif abs(tau1) > max_tau or abs(tau2) > max_tau:
                    reason = "x"
                elif abs(m[5] - ctl.y_d) > max_pos or (not ctl.contact and abs(m[4] - ctl.x_d) > max_pos):
                    reason = "x"
            if level >= 6:
                w_norm, w6_norm = (weights.norm(), weights.stiffness_norm()) if ctl.contact else (0.0, 0.0)
            if level >= 7:
                x_e = m[ix_e] if ix_e is not None else math.nan
                k_e = m[ik_e] if ik_e is not None else math.nan
                append_row((t, m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], x_e, k_e,
                            ctl.x_d, ctl.y_d, ctl.f_d, ctl.e_f, m[5] - ctl.y_d, ctl.xr_dot, ctl.yr_dot,
                            ctl.z_x, ctl.z_y, ctl.omega_sum, w_norm, w6_norm, tau1, tau2, float(ctl.contact)))
            if level >= 8:
                n_done = n + 1
                if reason is not None:
                    break
                if progress is not None and n % stride == 0:
                    progress(n, N)
                if n == N:
                    break
            y = pstep(t, (t0 + (n + 1) * h) - t, tau1, tau2)  # ends on the grid, as the master
        return time.process_time() - c0
    finally:
        plant.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    N, R = args.steps, args.repeat
    fmu_path = ensure_fmu()
    print(f"Master loop built up piece by piece, paper/4.1_ke40k, {N} steps of 1 ms, "
          f"CPU time, best of {R}: us per step")
    print(f"  {'piece':66s} {'reference':>10s} {'fast':>8s}")
    best = {}
    for impl in ("reference", "fast"):
        s = load_scenario(ROOT / "scenarios/paper/4.1_ke40k.toml",
                          [f"run.stop_time={N * 1e-3!r}", f'controller.implementation="{impl}"'])
        times = {lvl: [] for lvl in range(1, len(PIECES) + 1)}
        for _ in range(R):
            for lvl in times:  # interleaved, so a busy spell hits every level alike
                times[lvl].append(loop(s, fmu_path, lvl))
        best[impl] = [1e6 * min(v) / N for v in times.values()]
    for i, piece in enumerate(PIECES):
        d = [best[k][i] - (best[k][i - 1] if i else 0.0) for k in ("reference", "fast")]
        print(f"  {piece:66s} {d[0]:10.2f} {d[1]:8.2f}")
    print(f"  {'whole loop body':66s} {best['reference'][-1]:10.2f} {best['fast'][-1]:8.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
