"""Tests of fatcosim.studies.plots on synthetic runs (content, not pixels; no FMU)."""

from __future__ import annotations

import multiprocessing as mp

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.image import imread

from fatcosim.studies import plots

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def make_columns(n: int = 601, *, with_wall: bool = True) -> dict[str, np.ndarray]:
    """A plausible run on 0..0.6 s: contact from 0.08 s, decaying e_f."""
    t = np.linspace(0.0, 0.6, n)
    contact = (t >= 0.08).astype(float)
    f_d = np.clip(500.0 * (t - 0.08), 0.0, 25.0)
    e_f = 0.5 * np.exp(-(t - 0.08) / 0.03) * contact
    f_e = f_d + e_f
    x_e = 0.042 + 0.001 * np.sin(2 * np.pi * t / 0.3)
    k_e = 40000.0 + 5000.0 * t
    s = np.clip(t / 0.15, 0.0, 1.0)
    x_d = 0.034 + 0.006 * (10 * s**3 - 15 * s**4 + 6 * s**5)
    y_d = 0.025 + 0.015 * (1 - np.cos(np.pi * t / 0.6)) / 2
    e_y = 0.9e-3 * (1 - np.exp(-t / 0.05))
    y = y_d + e_y
    x = np.where(contact > 0, x_e + f_e / k_e, x_d)
    w_norm = 1.0 + 10.0 * t
    zeros = np.zeros_like(t)
    cols = dict(
        time=t, q1=zeros, q2=zeros, dq1=zeros, dq2=zeros, x=x, y=y,
        vx=np.gradient(x, t), vy=np.gradient(y, t), f_e=f_e, x_e=x_e, k_e=k_e,
        x_d=x_d, y_d=y_d, f_d=f_d, e_f=e_f, e_y=e_y, xr_dot=zeros,
        yr_dot=zeros, z_x=zeros, z_y=zeros, omega_sum=zeros, w_norm=w_norm,
        tau1=zeros, tau2=zeros, contact=contact,
    )
    if not with_wall:
        cols["x_e"] = np.full_like(t, np.nan)
        cols["k_e"] = np.full_like(t, np.nan)
    return cols


def lines_by_label(ax):
    return {ln.get_label(): ln for ln in ax.get_lines() if not ln.get_label().startswith("_")}


def texts(ax):
    return [txt.get_text() for txt in ax.texts]


def assert_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    img = imread(str(path))
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    # not blank: more than one colour present
    assert float(np.ptp(img[..., :3])) > 0.1


# ---------------------------------------------------------------- force


def test_force_figure_content():
    cols = make_columns()
    fig = plots.force_figure(cols, title="Case", t_eval=0.15)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 2
    ax_f, ax_e = fig.axes
    top = lines_by_label(ax_f)
    assert set(top) == {"f_e [N]", "f_d [N]"}
    np.testing.assert_array_equal(top["f_e [N]"].get_ydata(), cols["f_e"])
    np.testing.assert_array_equal(top["f_d [N]"].get_ydata(), cols["f_d"])
    np.testing.assert_array_equal(top["f_e [N]"].get_xdata(), cols["time"])
    assert top["f_e [N]"].get_linestyle() == "-"
    assert top["f_d [N]"].get_linestyle() == "--"
    bottom = lines_by_label(ax_e)
    assert list(bottom) == ["e_f = f_e - f_d [N]"]
    np.testing.assert_array_equal(bottom["e_f = f_e - f_d [N]"].get_ydata(), cols["e_f"])
    assert "[s]" in ax_e.get_xlabel()
    assert "[N]" in ax_f.get_ylabel() and "[N]" in ax_e.get_ylabel()
    assert fig._suptitle.get_text() == "Case"
    # window shaded
    assert any(p.get_label() == "evaluation window" for p in ax_e.patches)


def test_force_figure_zooms_error_panel_on_window():
    cols = make_columns()
    fig = plots.force_figure(cols, t_eval=0.15)
    ax_e = fig.axes[1]
    t, e_f = cols["time"], cols["e_f"]
    win = e_f[t >= 0.15]
    lo, hi = ax_e.get_ylim()
    assert lo <= win.min() and hi >= win.max()
    # the 0.5 N transient before the window is cut off
    assert hi < 0.2 * e_f.max()


def test_force_figure_ylim_robust_to_nan_and_empty_window():
    cols = make_columns()
    cols["e_f"] = cols["e_f"].copy()
    cols["e_f"][::7] = np.nan
    cols["e_f"][3] = np.inf
    fig = plots.force_figure(cols, t_eval=0.15)
    lo, hi = fig.axes[1].get_ylim()
    assert np.isfinite(lo) and np.isfinite(hi) and lo < hi
    # window after the end of the run: falls back to all finite data
    fig = plots.force_figure(cols, t_eval=(5.0, 6.0))
    lo, hi = fig.axes[1].get_ylim()
    assert np.isfinite(lo) and np.isfinite(hi) and lo < hi
    # all-NaN error and a constant error
    cols["e_f"] = np.full_like(cols["time"], np.nan)
    plots.force_figure(cols, t_eval=0.15)
    cols["e_f"] = np.zeros_like(cols["time"])
    lo, hi = plots.force_figure(cols, t_eval=0.15).axes[1].get_ylim()
    assert lo < 0.0 < hi


def test_force_figure_metrics_text():
    cols = make_columns()
    fig = plots.force_figure(
        cols, t_eval=0.15, metrics={"max_abs_ef": 0.0921, "rms_ef": 0.0589}
    )
    # a line above the error panel (its title), not a box on the data
    assert fig.axes[1].get_title(loc="left") == "max |e_f| = 0.092 N, RMS = 0.059 N (t >= 0.15 s)"
    assert texts(fig.axes[1]) == []
    fig = plots.force_figure(cols)
    assert fig.axes[1].get_title(loc="left") == "" and texts(fig.axes[1]) == []


@pytest.mark.parametrize("t_peak, sign", [(0.16, 1.0), (0.59, 1.0), (0.16, -1.0), (0.59, -1.0), (0.35, 1.0)])
def test_force_figure_never_covers_the_peak(t_peak, sign):
    """Issue 23: the legend or the metrics box covered the max |e_f| peak (4.1 k_e = 40000 at
    the top right, Case 3 at the top left). The peak is marked where metrics say it is, and
    neither legend nor the metrics line overlaps the marker, wherever the peak is."""
    cols = make_columns()
    t = cols["time"]
    e_f = 0.02 * np.sin(40 * t)
    i = int(np.argmin(np.abs(t - t_peak)))
    e_f[i] = sign * 0.5
    cols["e_f"] = e_f
    metrics = {"max_abs_ef": 0.5, "rms_ef": 0.05, "t_max_abs_ef": float(t[i])}
    fig = plots.force_figure(cols, t_eval=0.15, metrics=metrics)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax_f, ax_e = fig.axes
    (marker,) = [ln for ln in ax_e.get_lines() if ln.get_label().startswith("max |e_f|")]
    assert (marker.get_xdata()[0], marker.get_ydata()[0]) == (t[i], sign * 0.5)
    lo, hi = ax_e.get_ylim()
    assert lo < sign * 0.5 < hi  # the peak is inside the panel
    box = marker.get_window_extent(renderer)
    covers = [ax_e.get_legend().get_window_extent(renderer), ax_f.get_legend().get_window_extent(renderer),
              ax_e.title.get_window_extent(renderer), ax_e._left_title.get_window_extent(renderer)]
    assert not any(box.overlaps(c) for c in covers), (box, covers)


def test_force_figure_missing_column():
    cols = make_columns()
    del cols["f_d"]
    with pytest.raises(KeyError, match="f_d"):
        plots.force_figure(cols)


# ---------------------------------------------------------------- position


def test_position_figure_content():
    cols = make_columns()
    fig = plots.position_figure(cols, title="pos", x_e_guess=0.042)
    assert len(fig.axes) == 3
    ax_x, ax_y, ax_ey = fig.axes
    top = lines_by_label(ax_x)
    assert set(top) == {
        "x [m]", "x_e (true) [m]", "x'_e (guess) [m]", "x_d (free space) [m]",
        "x_d (5) = x_e + f_d/k_e [m]",
    }
    np.testing.assert_array_equal(top["x [m]"].get_ydata(), cols["x"])
    np.testing.assert_array_equal(top["x_e (true) [m]"].get_ydata(), cols["x_e"])
    np.testing.assert_array_equal(top["x_d (free space) [m]"].get_ydata(), cols["x_d"])
    assert np.allclose(top["x'_e (guess) [m]"].get_ydata(), 0.042)

    xd5 = np.asarray(top["x_d (5) = x_e + f_d/k_e [m]"].get_ydata(), dtype=float)
    inside = cols["contact"] > 0.5
    assert np.all(np.isnan(xd5[~inside]))
    np.testing.assert_allclose(
        xd5[inside], cols["x_e"][inside] + cols["f_d"][inside] / cols["k_e"][inside]
    )

    mid = lines_by_label(ax_y)
    assert set(mid) == {"y [m]", "y_d [m]"}
    np.testing.assert_array_equal(mid["y [m]"].get_ydata(), cols["y"])
    np.testing.assert_array_equal(mid["y_d [m]"].get_ydata(), cols["y_d"])
    assert mid["y_d [m]"].get_linestyle() == "--"

    err = lines_by_label(ax_ey)
    (ln,) = err.values()
    np.testing.assert_allclose(ln.get_ydata(), 1e3 * cols["e_y"])
    assert "mm" in ax_ey.get_ylabel()
    assert "[s]" in ax_ey.get_xlabel()


def test_position_figure_without_wall_or_guess():
    cols = make_columns(with_wall=False)
    fig = plots.position_figure(cols)
    labels = set(lines_by_label(fig.axes[0]))
    assert labels == {"x [m]", "x_d (free space) [m]"}
    # the missing wall is said, not dropped silently (issue 11)
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()][-1] == plots.X_E_MISSING
    assert plots.force_consistent_xd(cols) is None
    # absent columns are treated the same as all-NaN
    cols = make_columns()
    del cols["x_e"], cols["k_e"]
    fig = plots.position_figure(cols)
    assert set(lines_by_label(fig.axes[0])) == {"x [m]", "x_d (free space) [m]"}
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()][-1] == plots.X_E_MISSING
    # with the wall there is no such note
    legend = plots.position_figure(make_columns()).axes[0].get_legend()
    assert plots.X_E_MISSING not in [t.get_text() for t in legend.get_texts()]


def test_force_consistent_xd_zero_stiffness_is_nan():
    cols = make_columns()
    cols["k_e"] = cols["k_e"].copy()
    cols["k_e"][300] = 0.0
    xd5 = plots.force_consistent_xd(cols)
    assert np.isnan(xd5[300])
    assert np.isfinite(xd5[301])


# ---------------------------------------------------------------- overlay


def test_overlay_error_one_line_per_run():
    runs = []
    for k, scale in [("k'_e = 20000", 1.0), ("k'_e = 50000", 2.0), ("k'_e = 100000", 3.0)]:
        cols = make_columns()
        cols["e_f"] = scale * cols["e_f"]
        runs.append((k, cols))
    fig = plots.overlay_figure(runs, title="Fig. 4", t_eval=0.15)
    assert len(fig.axes) == 1
    (ax,) = fig.axes
    lines = lines_by_label(ax)
    assert list(lines) == [label for label, _ in runs]
    for label, cols in runs:
        np.testing.assert_array_equal(lines[label].get_ydata(), cols["e_f"])
    colours = {ln.get_color() for ln in lines.values()}
    assert len(colours) == 3
    assert [t.get_text() for t in ax.get_legend().get_texts()][:3] == [l for l, _ in runs]


def test_overlay_force_draws_fd_once():
    runs = [("a", make_columns()), ("b", make_columns())]
    fig = plots.overlay_figure(runs, signal="f_e")
    lines = lines_by_label(fig.axes[0])
    assert list(lines) == ["a", "b", "f_d [N]"]
    assert lines["f_d [N]"].get_linestyle() == "--"
    np.testing.assert_array_equal(lines["f_d [N]"].get_ydata(), runs[0][1]["f_d"])


def test_overlay_rejects_bad_input():
    with pytest.raises(ValueError):
        plots.overlay_figure([])
    with pytest.raises(TypeError):
        plots.overlay_figure(make_columns())
    with pytest.raises(KeyError):
        plots.overlay_figure([("a", make_columns())], signal="nope")


# ---------------------------------------------------------------- weights


def test_weights_figure():
    a = make_columns()
    b = make_columns()
    b["w_norm"] = np.exp(10 * b["time"])
    fig = plots.weights_figure([("sigma-mod", a), ("no sigma", b)], logy=True)
    (ax,) = fig.axes
    lines = lines_by_label(ax)
    assert list(lines) == ["sigma-mod", "no sigma"]
    np.testing.assert_array_equal(lines["no sigma"].get_ydata(), b["w_norm"])
    assert ax.get_yscale() == "log"
    assert plots.weights_figure([("a", a)]).axes[0].get_yscale() == "linear"


# ---------------------------------------------------------------- files


def test_all_figures_write_png(tmp_path):
    cols = make_columns()
    paths = [
        tmp_path / "force.png",
        tmp_path / "sub" / "position.png",
        tmp_path / "overlay.png",
        tmp_path / "weights.png",
    ]
    plots.force_figure(cols, t_eval=0.15, metrics={"max_abs_ef": 0.1, "rms_ef": 0.05}, path=paths[0])
    plots.position_figure(cols, x_e_guess=0.042, path=paths[1])
    plots.overlay_figure([("a", cols), ("b", cols)], path=paths[2])
    plots.weights_figure([("a", cols)], path=paths[3])
    for p in paths:
        assert_png(p)
    # 120 dpi at 7 x 5 inch
    img = imread(str(paths[3]))
    assert img.shape[:2] == (600, 840)


def test_save_returns_path(tmp_path):
    fig = plots.weights_figure([("a", make_columns())])
    out = plots.save(fig, str(tmp_path / "w.png"))
    assert out == tmp_path / "w.png"
    assert_png(out)


def _worker(path):
    plots.force_figure(make_columns(), t_eval=0.15, path=path)
    return path


def test_parallel_processes(tmp_path):
    ctx = mp.get_context("spawn")
    paths = [str(tmp_path / f"f{i}.png") for i in range(2)]
    with ctx.Pool(2) as pool:
        done = pool.map(_worker, paths)
    assert done == paths
    for p in paths:
        assert_png(tmp_path / p.rsplit("/", 1)[1])


def test_no_pyplot_import():
    import subprocess
    import sys

    code = (
        "import sys, fatcosim.studies.plots as p; "
        "import numpy as np; "
        "t = np.linspace(0, 1, 5); "
        "p.weights_figure([('a', {'time': t, 'w_norm': t})]); "
        "print('matplotlib.pyplot' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_heat_map_text_is_readable_on_every_cell():
    """Issue 23: the sweep heat map printed black numbers on dark cells. Each number's colour
    is the one of black and white that contrasts with its cell (relative luminance)."""
    from matplotlib.colors import to_rgba
    from fatcosim.studies.sweep import sweep_figure

    rows = [{"scenario": "s", "point": {"a": float(a), "b": float(b)}, "status": "complete",
             "max_abs_ef": 0.1 + a + 3 * b} for a in range(3) for b in range(3)]
    rows[4] = dict(rows[4], status="diverged", max_abs_ef=None)  # a failed cell: its status in red
    fig = sweep_figure(rows, [["a"], ["b"]], ["s"])
    ax = fig.axes[0]
    im = ax.images[0]
    seen = set()
    for txt in ax.texts:
        j, i = (round(c) for c in txt.get_position())
        value = im.get_array()[i, j]
        if np.ma.is_masked(value) or not np.isfinite(value):
            assert txt.get_text() == "diverged" and to_rgba(txt.get_color()) == to_rgba("r")
            continue
        r, g, b, _ = im.cmap(im.norm(float(value)))
        light = 0.2126 * r + 0.7152 * g + 0.0722 * b > 0.5
        assert to_rgba(txt.get_color()) == to_rgba("k" if light else "w"), (txt.get_text(), value)
        seen.add(light)
    assert seen == {True, False}  # both kinds of cell were there


def test_baselines_delay_figure_has_no_empty_panel():
    """Issue 23: `baselines --only delay bias` drew a delay/filter figure whose filter half was
    empty. A column is drawn only for a block that ran, and every panel drawn has data."""
    from fatcosim.studies.baselines import aggregate, delay_fig

    def row(block, setting, value, law="fat"):
        return {"block": block, "case": "4.1_ke40k", "variant": law, "law": law, "setting": setting,
                "status": "complete", "max_abs_ef": value, "rms_ef": value / 2, "rms_ef_measured": None,
                "lost_contact": 0.0, "chatter_fx": None, "noise_gain_fx": None, "kv_final": None}

    delay_only = aggregate([row("delay", f"sensor.delay_samples={d}", 0.09 * (1 + 9 * d)) for d in (0, 1, 2)]
                           + [row("bias", "sensor.bias=0.05", 0.1)])
    fig = delay_fig(delay_only)
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert len(shown) == 1 and "delay" in shown[0].get_xlabel()
    assert all(any(len(ln.get_xdata()) for ln in ax.get_lines()) for ax in shown)
    both = aggregate([row("delay", "sensor.delay_samples=1", 0.9), row("filter", "sensor.cutoff_hz=300.0", 0.2)])
    assert [ax.get_xlabel() for ax in delay_fig(both).axes] == [
        "sensor delay [samples of 1 ms]", "first-order filter cutoff [Hz]"]


@pytest.mark.parametrize("coupling, status, title", [
    ("sequential", "complete", "4.1_ke40k"),
    ("jacobi", "complete", "4.1_ke40k, Jacobi coupling"),
    ("jacobi", "diverged", "4.1_ke40k, Jacobi coupling (diverged: |f_e| > 1e4 N)"),
])
def test_run_figures_say_the_coupling_they_hold_for(monkeypatch, tmp_path, coupling, status, title):
    """A run folder's figures name a non-default coupling (the controller one sample late) in
    their title, so a Jacobi figure is not read as the sequential loop's."""
    from fatcosim.scenario.schema import load_scenario
    from pathlib import Path

    scen = load_scenario(Path(__file__).resolve().parents[1] / "scenarios/paper/4.1_ke40k.toml",
                         [f"run.coupling={coupling}"])
    seen = []
    monkeypatch.setattr(plots, "force_figure", lambda cols, **kw: seen.append(kw["title"]))
    monkeypatch.setattr(plots, "position_figure", lambda cols, **kw: seen.append(kw["title"]))
    plots.run_figures(tmp_path, scen, {"status": status, "reason": "|f_e| > 1e4 N"}, {})
    assert seen == [title, title]
