"""Figures like the paper's (Figs. 2-13), headless.

Every function builds a :class:`matplotlib.figure.Figure` with its own
:class:`~matplotlib.backends.backend_agg.FigureCanvasAgg` (no pyplot state),
so figures can be made in worker processes and without a display.

Input is a run's ``columns``: a mapping name -> 1-D array, all of one length,
in SI units (s, m, m/s, N, N/m, N m); see ``docs/architecture.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = [
    "force_figure",
    "position_figure",
    "overlay_figure",
    "weights_figure",
    "save",
    "metrics_text",
    "force_consistent_xd",
    "DPI",
    "FIGSIZE",
    "X_E_MISSING",
    "minmax_indices",
    "place_axes",
]

#: Resolution of saved PNG files [dots per inch].
DPI = 120
#: Default figure size [inch].
FIGSIZE = (7.0, 5.0)

# Consistent colours: measured signals solid, references dashed.
_C_MEAS = "C0"  # f_e, x, y, e_f
_C_REF = "k"  # f_d, y_d, free-space x_d
_C_XE = "tab:blue"  # true wall location (the paper's blue line)
_C_XE_GUESS = "tab:green"  # initial estimate x'_e (the paper's green line)
_C_XD5 = "tab:red"  # force-consistent x_d of (5)
_C_ERR = "tab:purple"  # y error
_C_WINDOW = "0.88"  # evaluation-window shading
_C_PEAK = "tab:red"  # the max |e_f| marker
_REF_STYLE = "--"
#: The note position_figure writes when the run has no true wall location (a plant without x_e).
X_E_MISSING = "x_e (true): not available,\nthe plant has no x_e output"
# legend to the right of the axes (crowded position panels)
_OUTSIDE_LEGEND = dict(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize="small")

#: Axis labels of the signals ``overlay_figure`` knows about.
_SIGNAL_LABELS = {
    "e_f": "e_f = f_e - f_d [N]",
    "f_e": "force [N]",
    "f_d": "f_d [N]",
    "e_y": "e_y = y - y_d [m]",
    "x": "x [m]",
    "y": "y [m]",
    "w_norm": "||W||, all weights [-]",
    "w6_norm": "|W6| or ||W6v||, stiffness weight [-]",
    "omega_sum": "sum of the Omegas of (8) [N]",
    "tau1": "tau1 [N m]",
    "tau2": "tau2 [N m]",
}


# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------


def minmax_indices(y: np.ndarray, columns: int) -> np.ndarray:
    """Indices of the samples that keep a trace's look when drawn ``columns`` pixels wide.

    The samples are cut into ``columns`` runs of ``k = ceil(n / columns)`` consecutive ones (a
    pixel column each: the time grid is uniform, ``t = t0 + n h``); of each run the first sample,
    the smallest and the largest finite ones, and the first NaN if it has one (a break of the
    line stays a break), plus the last sample, in time order. A line through them covers in
    every pixel column the range the full trace covers there.

    Parameters
    ----------
    y : 1-D array
        The samples.
    columns : int
        How many pixel columns the trace is drawn on (>= 1).

    Returns
    -------
    numpy.ndarray
        Sorted unique indices into ``y``; all of them when ``y`` has no more than
        ``4 * columns`` samples.
    """
    y = np.asarray(y, dtype=float)
    n = y.size
    if n <= 4 * columns:
        return np.arange(n)
    k = -(-n // columns)
    rows = -(-n // k)
    pad = rows * k - n
    nan = np.isnan(y)
    lo = np.concatenate([np.where(nan, np.inf, y), np.full(pad, np.inf)]).reshape(rows, k)
    hi = np.concatenate([np.where(nan, -np.inf, y), np.full(pad, -np.inf)]).reshape(rows, k)
    base = np.arange(rows) * k
    keep = [base, base + lo.argmin(axis=1), base + hi.argmax(axis=1), [n - 1]]
    nan_rows = np.concatenate([nan, np.zeros(pad, bool)]).reshape(rows, k)
    has_nan = nan_rows.any(axis=1)
    keep.append(base[has_nan] + nan_rows[has_nan].argmax(axis=1))
    idx = np.unique(np.concatenate(keep))
    return idx[idx < n]


def _plot(ax, t: np.ndarray, y: np.ndarray, *args, **kwargs):
    """``ax.plot(t, y, ...)`` of a long trace through its `minmax_indices` for the figure's width."""
    columns = max(1, int(ax.figure.get_figwidth() * DPI))
    i = minmax_indices(y, columns)
    return ax.plot(t[i], y[i], *args, **kwargs) if i.size < y.size else ax.plot(t, y, *args, **kwargs)


def _fit_time_axis(ax, t: np.ndarray) -> None:
    """Set the x axis to the finite time range of the data (left alone when there is none)."""
    if t.size and np.any(np.isfinite(t)):
        ax.set_xlim(float(np.nanmin(t)), float(np.nanmax(t)))


def save(fig: Figure, path: str | Path) -> Path:
    """Save a figure as a PNG at :data:`DPI` dots per inch.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure; a canvas is attached if it has none.
    path : str or pathlib.Path
        Target file; missing parent directories are created.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    path = Path(path)
    if path.parent and not path.parent.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    fig.savefig(path, dpi=DPI, format="png")
    return path


def _new_figure(nrows: int, *, sharex: bool = True, layout: str | None = "tight") -> tuple[Figure, list]:
    """A figure of ``nrows`` stacked axes; ``layout=None``: placed by `place_axes` in `_finish`."""
    fig = Figure(figsize=FIGSIZE, layout=layout)
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, 1, sharex=sharex, squeeze=False)[:, 0]
    return fig, list(axes)


def _finish(fig: Figure, title: str, path: str | Path | None) -> Figure:
    suptitle = fig.suptitle(title) if title else None
    if fig.get_layout_engine() is None:
        place_axes(fig, suptitle)
    if path is not None:
        save(fig, path)
    return fig


# a gap [pt] kept between texts and between a text and the figure's edge
_GAP_PT = 4.0
# a line of text is this many times its font size high (matplotlib's default linespacing 1.2)
_LINE = 1.25


def _text_size(renderer, text) -> tuple[float, float]:
    """(width, height) [px] of a text artist's string in its font, measured without drawing; the
    height is that of a line of the font (ascender to descender: "x" and "Xg" take the same)."""
    s = text.get_text()
    if not s or not text.get_visible():
        return 0.0, 0.0
    w = renderer.get_text_width_height_descent(s, text.get_fontproperties(), ismath=False)[0]
    return w, renderer.points_to_pixels(_LINE * text.get_fontsize())


def place_axes(fig: Figure, suptitle=None) -> None:
    """Place a column of axes with margins computed from what stands around them.

    What ``layout="tight"`` finds by rendering the figure once more, measured from the font
    metrics of the strings alone (``renderer.get_text_width_height_descent``, no drawing): the
    left margin from the widest y tick label and the y label, the right margin from the widest
    legend placed right of its axes (``bbox_to_anchor`` beyond the axes), the top from the
    suptitle and the first axes' title, the bottom from the x tick labels and the x label, the
    gaps between axes from the titles and offset texts between them. Saves one render of a
    figure (docs/performance.md, issue 24).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        A figure with an Agg canvas and one column of axes (`_new_figure` with ``layout=None``),
        drawn on already (limits, legends, labels and titles set).
    suptitle : matplotlib.text.Text, optional
        The figure's title, if it has one.
    """
    renderer = fig.canvas.get_renderer()
    px = fig.dpi  # pixels per inch of the measurements
    W, H = fig.get_size_inches()
    gap = _GAP_PT / 72.0
    axes = fig.axes
    left = right = 0.0
    for ax in axes:
        ax.get_ylim()  # settle autoscaling before the tick labels are formatted
        labels = _tick_labels(ax.yaxis, ax.get_ylim())
        prop = ax.yaxis.get_major_ticks()[0].label1.get_fontproperties() if labels else None
        tick_w = max((_string_size(renderer, s, prop)[0] for s in labels), default=0.0) / px
        tick_len = (ax.yaxis.get_major_ticks()[0].get_tick_padding() if labels else 0.0) / 72.0
        label_h = _text_size(renderer, ax.yaxis.label)[1] / px
        left = max(left, gap + label_h + ax.yaxis.labelpad / 72.0 + tick_w + tick_len + gap)
        leg = ax.get_legend()
        if leg is not None and leg.get_bbox_to_anchor().x0 > ax.bbox.x1:
            # the legend's own width (its texts, handles, paddings) plus its anchor's offset
            leg_w = leg.get_window_extent(renderer).width / px
            fs = leg.get_texts()[0].get_fontsize() if leg.get_texts() else 10.0
            right = max(right, leg_w + leg.borderaxespad * fs / 72.0 + 0.015 * W + gap)
    right = max(right, gap + 0.1)  # room for the last x tick label's half
    # the suptitle hangs from y = 0.98 (matplotlib's default, va="top")
    top = gap + (0.02 * H + _text_size(renderer, suptitle)[1] / px if suptitle is not None else 0.0)
    top += _title_height(renderer, axes[0], px)
    if top <= gap:  # nothing above the axes: room for the top y tick label's upper half
        top = gap + 0.5 * _LINE * axes[0].yaxis.get_major_ticks()[0].label1.get_fontsize() / 72.0
    bottom_ax = axes[-1]
    x_label1 = bottom_ax.xaxis.get_major_ticks()[0].label1
    x_labels = _tick_labels(bottom_ax.xaxis, bottom_ax.get_xlim())
    xt_h = max([_text_size(renderer, x_label1)[1] / px, x_label1.get_fontsize() / 72.0]
               + [_string_size(renderer, s, x_label1.get_fontproperties())[1] / px for s in x_labels])
    bottom = (gap + _text_size(renderer, bottom_ax.xaxis.label)[1] / px + bottom_ax.xaxis.labelpad / 72.0
              + xt_h + bottom_ax.xaxis.get_major_ticks()[0].get_tick_padding() / 72.0 + gap)
    between = max([_title_height(renderer, ax, px) for ax in axes[1:]] + [0.0]) + 2 * gap
    n = len(axes)
    plot_h = H - top - bottom
    ax_h = (plot_h - (n - 1) * between) / n
    fig.subplots_adjust(left=left / W, right=1.0 - right / W, top=1.0 - top / H, bottom=bottom / H,
                        hspace=between / ax_h if n > 1 else 0.0)


def _tick_labels(axis, lim) -> list[str]:
    """The strings of an axis' major and minor tick labels inside ``lim`` (a log axis labels some
    minor ticks: ``2x10^-1``), as its formatters will format them."""
    lo, hi = sorted(lim)
    tol = 1e-12 * abs(hi - lo)
    out = []
    for locs, fmt in ((axis.get_majorticklocs(), axis.get_major_formatter()),
                      (axis.get_minorticklocs(), axis.get_minor_formatter())):
        locs = [v for v in locs if lo - tol <= v <= hi + tol]
        if locs:
            out += [s for s in fmt.format_ticks(locs) if s]
    return out


def _string_size(renderer, s: str, prop) -> tuple[float, float]:
    """(width, height) [px] of a tick label's string, mathtext (``$10^{-2}$``) included."""
    w, h, _ = renderer.get_text_width_height_descent(s, prop, ismath=s.count("$") >= 2)
    return w, h


def _title_height(renderer, ax, px: float) -> float:
    """Height [inch] above an axes: its title (any of the three, measured in the centre title's
    font, the largest of the defaults) or its y offset text (``1e-5``), and a pad."""
    hs = [ax.title.get_fontsize() for loc in ("left", "center", "right") if ax.get_title(loc)]
    if ax.yaxis.get_major_formatter().get_offset():
        hs.append(ax.yaxis.get_offset_text().get_fontsize())
    h = _LINE * max(hs, default=0.0) / 72.0
    return h + 6.0 / 72.0 if h else 0.0


def _col(columns: Mapping, name: str) -> np.ndarray:
    try:
        values = columns[name]
    except KeyError:
        raise KeyError(f"plot input lacks column {name!r}") from None
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"column {name!r} must be 1-D, got shape {arr.shape}")
    return arr


def _cols(columns: Mapping, *names: str) -> list[np.ndarray]:
    arrays = [_col(columns, n) for n in names]
    n0 = arrays[0].size
    for name, arr in zip(names, arrays):
        if arr.size != n0:
            raise ValueError(
                f"column {name!r} has {arr.size} samples, {names[0]!r} has {n0}"
            )
    return arrays


def _optional(columns: Mapping, name: str, n: int) -> np.ndarray | None:
    """A column that may be absent or all-NaN: None in that case."""
    if name not in columns:
        return None
    arr = _col(columns, name)
    if arr.size != n:
        raise ValueError(f"column {name!r} has {arr.size} samples, expected {n}")
    if not np.any(np.isfinite(arr)):
        return None
    return arr


def _window(t_eval, t: np.ndarray) -> tuple[float, float] | None:
    """(t0, t1) of the evaluation window, or None.

    ``t_eval`` is a start time (window to the end of the run) or a pair.
    """
    if t_eval is None:
        return None
    if np.ndim(t_eval) == 0:
        t0 = float(t_eval)
        t1 = float(np.nanmax(t)) if t.size and np.any(np.isfinite(t)) else t0
    else:
        t0, t1 = (float(v) for v in t_eval)
    if not (math.isfinite(t0) and math.isfinite(t1)):
        raise ValueError(f"bad evaluation window {t_eval!r}")
    if t1 < t0:  # the run stopped before the window opened
        return None
    return t0, t1


def _window_text(t_eval) -> str:
    if t_eval is None:
        return ""
    if np.ndim(t_eval) == 0:
        return f"t >= {float(t_eval):g} s"
    t0, t1 = (float(v) for v in t_eval)
    return f"{t0:g} s <= t <= {t1:g} s"


def _shade(ax, window: tuple[float, float] | None) -> None:
    if window is not None:
        ax.axvspan(*window, color=_C_WINDOW, zorder=0, label="evaluation window")


def _robust_ylim(values: np.ndarray, mask: np.ndarray | None = None):
    """y-limits fitting the finite ``values[mask]`` with a 10 % margin.

    Falls back to all finite values if the mask selects none, and returns
    None if there are no finite values at all.
    """
    finite = np.isfinite(values)
    sel = finite & mask if mask is not None else finite
    if not np.any(sel):
        sel = finite
    if not np.any(sel):
        return None
    lo = float(np.min(values[sel]))
    hi = float(np.max(values[sel]))
    span = hi - lo
    pad = 0.1 * span if span > 0 else max(0.1 * abs(hi), 1e-3)
    return lo - pad, hi + pad


def _fmt(v: float | None) -> str:
    if v is None:  # no sample in the evaluation window (e.g. a run that stopped early)
        return "n/a"
    v = float(v)
    if not math.isfinite(v):
        return str(v)
    return f"{v:.3f}" if (abs(v) >= 0.01 or v == 0.0) else f"{v:.3g}"


def metrics_text(metrics: Mapping, t_eval=None) -> str:
    """The force-error summary line, e.g.
    ``"max |e_f| = 0.092 N, RMS = 0.059 N (t >= 0.15 s)"``."""
    text = (
        f"max |e_f| = {_fmt(metrics['max_abs_ef'])} N, "
        f"RMS = {_fmt(metrics['rms_ef'])} N"
    )
    if t_eval is None:
        t_eval = metrics.get("t_eval")
    window = _window_text(t_eval)
    return f"{text} ({window})" if window else text


def _runs(runs) -> list[tuple[str, Mapping]]:
    if isinstance(runs, Mapping):
        raise TypeError("runs must be a list of (label, columns) pairs")
    out = []
    for item in runs:
        label, columns = item
        out.append((str(label), columns))
    if not out:
        raise ValueError("no runs to plot")
    return out


# --------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------


def force_figure(
    columns: Mapping,
    *,
    title: str = "",
    t_eval=None,
    metrics: Mapping | None = None,
    path: str | Path | None = None,
) -> Figure:
    """Force tracking, like the paper's Figs. 2, 5, 8, 10, 12, 13.

    Top panel: ``f_e`` (solid) and ``f_d`` (dashed) vs time. Bottom panel:
    ``e_f = f_e - f_d`` with the evaluation window shaded and the y-limits
    zoomed onto the finite errors inside it.

    Parameters
    ----------
    columns : mapping of str to 1-D array
        Needs ``time``, ``f_e``, ``f_d``, ``e_f``.
    title : str
        Figure title.
    t_eval : float or (float, float), optional
        Evaluation window: start time (to the end of the run) or (t0, t1) [s].
    metrics : mapping, optional
        With ``max_abs_ef`` and ``rms_ef`` [N]: shown as a line above the error panel (window
        from ``t_eval``, else ``metrics['t_eval']``); with ``t_max_abs_ef`` the peak is marked.
        Legends and this line stand outside the axes, so that they never cover the peak.
    path : str or pathlib.Path, optional
        If given, save the figure there as PNG.

    Returns
    -------
    matplotlib.figure.Figure
        Two axes: force, force error.
    """
    t, f_e, f_d, e_f = _cols(columns, "time", "f_e", "f_d", "e_f")
    window = _window(t_eval, t)
    fig, (ax_f, ax_e) = _new_figure(2, layout=None)

    _plot(ax_f, t, f_e, color=_C_MEAS, label="f_e [N]")
    _plot(ax_f, t, f_d, _REF_STYLE, color=_C_REF, label="f_d [N]")
    ax_f.set_ylabel("force [N]")
    # legends and the metrics line stand outside the axes: nothing covers a curve or the peak
    ax_f.legend(**_OUTSIDE_LEGEND)
    ax_f.grid(True)

    _shade(ax_e, window)
    ax_e.axhline(0.0, color="0.5", linewidth=0.8)
    _plot(ax_e, t, e_f, color=_C_MEAS, label="e_f = f_e - f_d [N]")
    ax_e.set_xlabel("time [s]")
    ax_e.set_ylabel("e_f [N]")
    ax_e.grid(True)
    mask = None if window is None else (t >= window[0]) & (t <= window[1])
    ylim = _robust_ylim(e_f, mask)
    if ylim is not None:
        ax_e.set_ylim(*ylim)
    peak = _peak(t, e_f, metrics)
    if peak is not None:
        ax_e.plot(*peak, "o", color=_C_PEAK, markerfacecolor="none", markersize=9, markeredgewidth=1.5,
                  label=f"max |e_f| (t = {peak[0]:.4g} s)", zorder=5)
    ax_e.legend(**_OUTSIDE_LEGEND)
    if metrics is not None:
        ax_e.set_title(metrics_text(metrics, t_eval), loc="left", fontsize="small")
    _fit_time_axis(ax_e, t)
    return _finish(fig, title, path)


def _peak(t: np.ndarray, e_f: np.ndarray, metrics: Mapping | None) -> tuple[float, float] | None:
    """(t, e_f) of the max |e_f| that ``metrics`` reports (``t_max_abs_ef``), on the recorded
    samples: the sample at that time (the nearest one in a decimated file). None without it."""
    if metrics is None or metrics.get("t_max_abs_ef") is None or not t.size:
        return None
    i = int(np.nanargmin(np.abs(t - float(metrics["t_max_abs_ef"]))))
    return (float(t[i]), float(e_f[i])) if np.isfinite(e_f[i]) else None


def force_consistent_xd(columns: Mapping) -> np.ndarray | None:
    """The paper's (5), ``x_d = x_e + f_d/k_e``, during contact, NaN elsewhere.

    Returns None when the run has no (finite) ``x_e`` or ``k_e``.
    """
    t, f_d, contact = _cols(columns, "time", "f_d", "contact")
    x_e = _optional(columns, "x_e", t.size)
    k_e = _optional(columns, "k_e", t.size)
    if x_e is None or k_e is None:
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        xd5 = x_e + f_d / k_e
    in_contact = np.nan_to_num(contact, nan=0.0) > 0.5
    xd5 = np.where(in_contact & np.isfinite(xd5), xd5, np.nan)
    return xd5


def position_figure(
    columns: Mapping,
    *,
    title: str = "",
    x_e_guess: float | None = None,
    path: str | Path | None = None,
) -> Figure:
    """Position response, like the paper's Figs. 3, 6, 9, 11.

    Three panels sharing the time axis:

    1. x direction: ``x`` (solid), the true ``x_e``, the guess ``x'_e``
       (horizontal line), the free-space reference ``x_d`` (dashed) and the
       force-consistent ``x_d = x_e + f_d/k_e`` of (5) during contact only;
    2. y direction: ``y`` (solid) and ``y_d`` (dashed);
    3. the y error ``e_y`` in millimetres.

    Curves needing ``x_e``/``k_e`` are left out when those are all NaN, and the x
    panel's legend then says so (`X_E_MISSING`).

    Parameters
    ----------
    columns : mapping of str to 1-D array
        Needs ``time, x, y, x_d, y_d, e_y, f_d, contact``; ``x_e``, ``k_e``
        optional.
    title : str
        Figure title.
    x_e_guess : float, optional
        The controller's initial wall estimate x'_e [m].
    path : str or pathlib.Path, optional
        If given, save the figure there as PNG.

    Returns
    -------
    matplotlib.figure.Figure
        Three axes: x, y, y error [mm].
    """
    t, x, y, x_d, y_d, e_y = _cols(columns, "time", "x", "y", "x_d", "y_d", "e_y")
    x_e = _optional(columns, "x_e", t.size)
    xd5 = force_consistent_xd(columns)
    fig, (ax_x, ax_y, ax_ey) = _new_figure(3, layout=None)

    _plot(ax_x, t, x, color=_C_MEAS, label="x [m]")
    if x_e is not None:
        _plot(ax_x, t, x_e, color=_C_XE, linewidth=2.0, alpha=0.6, label="x_e (true) [m]")
    if x_e_guess is not None:
        ax_x.axhline(
            float(x_e_guess), color=_C_XE_GUESS, linestyle="-", label="x'_e (guess) [m]"
        )
    _plot(ax_x, t, x_d, _REF_STYLE, color=_C_REF, label="x_d (free space) [m]")
    if xd5 is not None:
        _plot(ax_x, t, xd5, ":", color=_C_XD5, linewidth=2.0, label="x_d (5) = x_e + f_d/k_e [m]")
    ax_x.set_ylabel("x [m]")
    handles, labels = ax_x.get_legend_handles_labels()
    if x_e is None:  # say it in the legend rather than drop the wall silently
        from matplotlib.lines import Line2D
        handles.append(Line2D([], [], linestyle="none"))
        labels.append(X_E_MISSING)
    ax_x.legend(handles, labels, **_OUTSIDE_LEGEND)
    ax_x.grid(True)

    _plot(ax_y, t, y, color=_C_MEAS, label="y [m]")
    _plot(ax_y, t, y_d, _REF_STYLE, color=_C_REF, label="y_d [m]")
    ax_y.set_ylabel("y [m]")
    ax_y.legend(**_OUTSIDE_LEGEND)
    ax_y.grid(True)

    _plot(ax_ey, t, 1e3 * e_y, color=_C_ERR, label="e_y = y - y_d [mm]")
    ax_ey.set_ylabel("e_y [mm]")
    ax_ey.set_xlabel("time [s]")
    ax_ey.legend(**_OUTSIDE_LEGEND)
    ax_ey.grid(True)
    ylim = _robust_ylim(1e3 * e_y)
    if ylim is not None:
        ax_ey.set_ylim(*ylim)
    _fit_time_axis(ax_ey, t)
    return _finish(fig, title, path)


def overlay_figure(
    runs: Sequence[tuple[str, Mapping]],
    *,
    signal: str = "e_f",
    title: str = "",
    path: str | Path | None = None,
    t_eval=None,
) -> Figure:
    """One signal of several runs on one axis, like the paper's Figs. 4 and 7.

    Parameters
    ----------
    runs : sequence of (str, mapping)
        ``(label, columns)`` per run; one line per run, labelled ``label``.
    signal : str
        Column to plot (``"e_f"``, ``"f_e"``, ...). For ``"f_e"`` the first
        run's ``f_d`` is drawn once, dashed, labelled ``"f_d"``.
    title : str
        Figure title.
    path : str or pathlib.Path, optional
        If given, save the figure there as PNG.
    t_eval : float or (float, float), optional
        Evaluation window to shade; for ``signal="e_f"`` the y-limits are
        zoomed onto it.

    Returns
    -------
    matplotlib.figure.Figure
        One axis.
    """
    runs = _runs(runs)
    fig, (ax,) = _new_figure(1)
    t_all = []
    y_all = []
    for i, (label, columns) in enumerate(runs):
        t, v = _cols(columns, "time", signal)
        ax.plot(t, v, color=f"C{i % 10}", label=label)
        t_all.append(t)
        y_all.append(v)
    if signal == "f_e":
        t, f_d = _cols(runs[0][1], "time", "f_d")
        ax.plot(t, f_d, _REF_STYLE, color=_C_REF, label="f_d [N]")
    t_cat = np.concatenate(t_all)
    window = _window(t_eval, t_cat)
    _shade(ax, window)
    if signal == "e_f":
        ax.axhline(0.0, color="0.5", linewidth=0.8)
        if window is not None:
            y_cat = np.concatenate(y_all)
            mask = (t_cat >= window[0]) & (t_cat <= window[1])
            ylim = _robust_ylim(y_cat, mask)
            if ylim is not None:
                ax.set_ylim(*ylim)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(_SIGNAL_LABELS.get(signal, signal))
    ax.legend(loc="best", fontsize="small")
    ax.grid(True)
    _fit_time_axis(ax, t_cat)
    return _finish(fig, title, path)


def weights_figure(
    runs: Sequence[tuple[str, Mapping]],
    *,
    title: str = "",
    path: str | Path | None = None,
    logy: bool = False,
) -> Figure:
    """Norm of the adaptive weights vs time for one or more runs.

    Shows e.g. bounded (sigma-modification) against drifting weights.

    Parameters
    ----------
    runs : sequence of (str, mapping)
        ``(label, columns)`` per run; each needs ``time`` and ``w_norm``.
    title : str
        Figure title.
    path : str or pathlib.Path, optional
        If given, save the figure there as PNG.
    logy : bool
        Logarithmic y axis (non-positive values are not shown).

    Returns
    -------
    matplotlib.figure.Figure
        One axis.
    """
    runs = _runs(runs)
    fig, (ax,) = _new_figure(1)
    for i, (label, columns) in enumerate(runs):
        t, w = _cols(columns, "time", "w_norm")
        ax.plot(t, w, color=f"C{i % 10}", label=label)
    if logy:
        ax.set_yscale("log", nonpositive="mask")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("||w|| (all adaptive weights) [-]")
    ax.legend(loc="best", fontsize="small")
    ax.grid(True, which="both" if logy else "major")
    return _finish(fig, title, path)


def run_figures(folder: str | Path, scenario, metrics: Mapping, columns: Mapping) -> None:
    """A run folder's force.png and position.png (the renderer `fatcosim.engine.results.finish_run`
    is given): the title names the scenario, the coupling when it is not fatcosim's sequential
    loop (``run.coupling = "jacobi"``: the controller one sample late, docs/export.md), and the
    status and reason when the run did not complete."""
    folder = Path(folder)
    status = metrics.get("status") or ("complete" if metrics.get("stable") else "stopped")
    title = scenario.name + (", Jacobi coupling" if scenario.run.coupling == "jacobi" else "")
    title += "" if status == "complete" else f" ({status}: {metrics.get('reason')})"
    force_figure(columns, title=title, t_eval=scenario.run.t_eval, metrics=metrics, path=folder / "force.png")
    position_figure(columns, title=title, x_e_guess=scenario.controller.x_e_guess, path=folder / "position.png")
