"""The run figures' computed layout (`plots.place_axes`) and the min/max decimation of long traces
(`plots.minmax_indices`): content, not pixels; no FMU."""

from __future__ import annotations

import numpy as np
import pytest

from fatcosim.studies import plots
from test_plots import make_columns


def test_minmax_indices_hand_worked():
    # 9 samples on 2 columns: runs of k = 5, [0 5 -1 2 3] and [3 9 -4 1]
    y = np.array([0.0, 5.0, -1.0, 2.0, 3.0, 3.0, 9.0, -4.0, 1.0])
    # run 0: first 0, min at 2, max at 1; run 1 (from 5): first 5, max at 6, min at 7; last 8
    assert plots.minmax_indices(y, 2).tolist() == [0, 1, 2, 5, 6, 7, 8]


def test_minmax_indices_keeps_a_nan_break():
    y = np.array([1.0, np.nan, 3.0, 0.0, 2.0, 2.0, 2.0, 2.0, 2.0])
    # run 0: first 0, first NaN 1, max 3 at 2, min 0 at 3; run 1: all 2 -> its first, 5; last 8
    assert plots.minmax_indices(y, 2).tolist() == [0, 1, 2, 3, 5, 8]


def test_minmax_indices_short_trace_untouched():
    y = np.arange(40.0)
    assert plots.minmax_indices(y, 10).tolist() == list(range(40))


def test_minmax_indices_every_column_keeps_its_range():
    rng = np.random.default_rng(3)
    n, columns = 600_000, 840
    y = np.cumsum(rng.normal(size=n))
    y[123_456:130_000] = np.nan
    i = plots.minmax_indices(y, columns)
    k = -(-n // columns)
    assert i.size <= 4 * (-(-n // k)) + 1  # first, min, max, a NaN per column, the last
    for c in range(0, n, k):
        full = y[c:c + k]
        kept = y[i[(i >= c) & (i < c + k)]]
        if np.all(np.isnan(full)):
            assert np.all(np.isnan(kept))
            continue
        assert np.nanmin(kept) == np.nanmin(full) and np.nanmax(kept) == np.nanmax(full)
        assert np.isnan(kept).any() == np.isnan(full).any()


def test_force_figure_draws_a_long_trace_decimated_with_its_extremes():
    cols = make_columns(200_001)
    fig = plots.force_figure(cols, t_eval=0.15)
    line = fig.axes[1].get_lines()[1]  # after the zero line: e_f
    y = np.asarray(line.get_ydata())
    assert y.size < 10_000
    assert y.max() == cols["e_f"].max() and y.min() == cols["e_f"].min()


def _inside(inner, outer, tol=1.0):
    return (inner.x0 >= outer.x0 - tol and inner.x1 <= outer.x1 + tol
            and inner.y0 >= outer.y0 - tol and inner.y1 <= outer.y1 + tol)


@pytest.mark.parametrize("which", ["force", "position", "position_no_wall"])
def test_computed_layout_keeps_every_text_inside_and_apart(which):
    cols = make_columns(601, with_wall=which != "position_no_wall")
    metrics = {"max_abs_ef": 0.5, "rms_ef": 0.1, "t_max_abs_ef": 0.08, "t_eval": 0.15}
    if which == "force":
        fig = plots.force_figure(cols, title="4.1_ke40k (diverged: a long reason)", t_eval=0.15, metrics=metrics)
    else:
        fig = plots.position_figure(cols, title="4.1_ke40k", x_e_guess=0.0415)
    assert fig.get_layout_engine() is None  # placed by place_axes, not the tight layout
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    boxes = [ax.get_tightbbox(r) for ax in fig.axes]  # ticks, labels, titles, legends
    for b in boxes:
        assert _inside(b, fig.bbox)
    for upper, lower in zip(boxes, boxes[1:]):  # stacked top to bottom, none overlapping
        assert upper.y0 >= lower.y1 - 1.0
    title = fig._suptitle.get_window_extent(r)
    assert _inside(title, fig.bbox) and title.y0 >= boxes[0].y1 - 1.0
    # and the axes use the room: no margin wider than a third of the figure
    for ax in fig.axes:
        p = ax.get_position()
        assert p.x0 < 0.2 and p.x1 > 0.6


def test_run_without_plots_never_imports_matplotlib(tmp_path):
    """`fatcosim run --no-plots` draws nothing, so it must not pay matplotlib's import (issue 24:
    about 1 s of CPU, more than the rest of the run); with figures it does import it."""
    import subprocess
    import sys
    from pathlib import Path

    from fatcosim.plant.build import ensure_fmu

    ensure_fmu()
    scen = Path(__file__).resolve().parents[1] / "scenarios" / "paper" / "4.1_ke40k.toml"
    code = ("import sys; from fatcosim.cli import main; rc = main(sys.argv[1:]); "
            "print('MPL', 'matplotlib' in sys.modules); sys.exit(rc)")
    for flags, expected in ((["--no-plots"], "MPL False"), ([], "MPL True")):
        out = subprocess.run([sys.executable, "-c", code, "run", str(scen), "--set", "run.stop_time=0.05",
                              "--quiet", "--out", str(tmp_path / (flags[0][2:] if flags else "plots")), *flags],
                             capture_output=True, text=True)
        assert out.returncode == 0, out.stderr[-2000:]
        assert out.stdout.strip().splitlines()[-1] == expected


def _study_figure(which):
    """The sweep's and the tune's figures on data with log axes (mathtext tick labels), failed
    points at the top edge and a suptitle (before/after)."""
    from fatcosim.studies.sweep import sweep_figure
    from fatcosim.studies.tune import before_after_figure, convergence_figure
    if which == "sweep":
        rows = [{"scenario": name, "point": {"controller.k_f": float(x)},
                 "status": "complete" if x < 250 else "failed",
                 "max_abs_ef": float(0.05 * x ** 1.4) if x < 250 else None,
                 "rms_ef": float(0.01 * x ** 0.9) if x < 250 else None}
                for name in ("4.1_ke10k", "4.1_ke40k") for x in np.geomspace(5, 300, 6)]
        return sweep_figure(rows, [["controller.k_f"]], ["4.1_ke10k", "4.1_ke40k"])
    if which == "convergence":
        hist = [{"evaluation": i, "objective": 1e6 if i % 7 == 3 else 0.02 + 2.0 / (1 + i)} for i in range(30)]
        return convergence_figure(hist, "max_abs_ef")
    t = np.linspace(0.0, 1.0, 501)
    cols = {"time": t, "f_e": 10 * (1 - np.exp(-t / 0.05)), "f_d": np.full_like(t, 10.0)}
    cols["e_f"] = cols["f_d"] - cols["f_e"]
    return before_after_figure("4.1_ke10k", cols, cols, 0.5, {"max_abs_ef": 0.8}, {"max_abs_ef": 0.1})


@pytest.mark.parametrize("which", ["sweep", "convergence", "before_after"])
def test_study_figures_are_placed_with_every_text_inside_and_apart(which):
    fig = _study_figure(which)
    assert fig.get_layout_engine() is None  # place_axes, not the tight layout (one render less)
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    boxes = [ax.get_tightbbox(r) for ax in fig.axes]
    for b in boxes:
        assert _inside(b, fig.bbox)
    for upper, lower in zip(boxes, boxes[1:]):
        assert upper.y0 >= lower.y1 - 1.0
    if fig._suptitle is not None:
        title = fig._suptitle.get_window_extent(r)
        assert _inside(title, fig.bbox) and title.y0 >= boxes[0].y1 - 1.0
    for ax in fig.axes:  # and the axes use the room
        p = ax.get_position()
        assert p.x0 < 0.2 and p.x1 > 0.8
    assert fig.axes[0].get_position().y1 > 0.85 and fig.axes[-1].get_position().y0 < 0.15
