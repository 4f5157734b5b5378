"""The members of a tune's evaluation beyond its scenarios as given: the hold (every run continued
past its scored window, its growth over the hold) and the perturbations (``--perturb KEY=V1,V2``);
see `fatcosim.studies.tune`'s module docstring."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from .objective import TuneError
from .space import parse_grid

__all__ = ["HOLD_WINDOWS", "Perturbation", "parse_perturb", "hold_horizon", "hold_metrics"]

#: The default hold horizon is at least this many scored windows past the window's end.
HOLD_WINDOWS = 5


def hold_horizon(run, hold: float | None) -> float | None:
    """The end time [s] a scenario's runs are continued to (None: no hold).

    Parameters
    ----------
    run : RunConfig
        The scenario's ``[run]`` (start, stop, t_eval, step).
    hold : float or None
        ``None``: the default, ``start + max(5 (stop - start), (stop - start) + 5 (stop - t_eval))``
        (at least 5 scored windows past the window; 3 s for the paper's 0.6 s runs); ``0``: no hold;
        otherwise the end time itself, which must be past ``stop_time``.

    Returns
    -------
    float or None
        The end time on the run's grid ``start + n h``, or None for no hold.
    """
    t0, stop, h = run.start_time, run.stop_time, run.step
    if hold is None:
        end = t0 + max(HOLD_WINDOWS * (stop - t0), (stop - t0) + HOLD_WINDOWS * (stop - run.t_eval))
    elif hold == 0:
        return None
    else:
        end = float(hold)
        if not math.isfinite(end) or end <= stop + 0.5 * h:
            raise TuneError(f"--hold {hold!r}: the hold must end after the scored window (stop_time = {stop!r} s); "
                            "0 turns it off")
    n = math.ceil((end - t0) / h - 1e-9)
    return float(t0 + n * h)


def hold_metrics(columns: dict, t_eval: float, window_end: float, t_end: float) -> dict:
    """Window and growth figures of one run continued past its scored window.

    Parameters
    ----------
    columns : dict of str to ndarray
        The run's samples (``time``, ``e_f``, ``w_norm``, ``contact``), up to ``t_end`` or its failure.
    t_eval, window_end, t_end : float
        The scored window is ``[t_eval, window_end]``; the hold ``(window_end, t_end]``.

    Returns
    -------
    dict
        ``max_abs_ef_window`` (max |e_f| in contact in the scored window, None without contact);
        ``growth_ef`` and ``growth_w``: the max of |e_f| (in contact) and of ||W|| over the second half of
        the hold divided by their max over its first half (1.0 when both are 0; None when the run did
        not reach the hold's second half); ``hold_end``: ``t_end``.
    """
    t = np.asarray(columns["time"], dtype=float)
    e = np.abs(np.asarray(columns["e_f"], dtype=float))
    w = np.abs(np.asarray(columns["w_norm"], dtype=float))
    contact = np.asarray(columns["contact"]) > 0.5
    tol = 5e-10
    win = contact & (t >= t_eval - tol) & (t <= window_end + tol) & np.isfinite(e)
    out: dict = {"max_abs_ef_window": float(e[win].max()) if win.any() else None, "hold_end": float(t_end),
                 "growth_ef": None, "growth_w": None}
    mid = 0.5 * (window_end + t_end)
    first = (t > window_end + tol) & (t <= mid + tol)
    second = (t > mid + tol) & (t <= t_end + tol)
    if not len(t) or t[-1] < t_end - tol or not second.any():
        return out

    def ratio(a, b):
        a = float(np.max(a)) if a.size else 0.0
        b = float(np.max(b)) if b.size else 0.0
        if not (math.isfinite(a) and math.isfinite(b)):
            return math.inf
        return 1.0 if a == 0.0 else (a / b if b > 0.0 else math.inf)
    out["growth_ef"] = ratio(e[second & contact], e[first & contact])
    out["growth_w"] = ratio(w[second], w[first])
    return out


@dataclass(frozen=True)
class Perturbation:
    """One perturbed condition a candidate is also scored at.

    ``value`` is a TOML value for ``key``, or None when ``factor`` scales the scenario's own value
    (a number, or every term of a profile such as ``environment.k_e``).
    """

    key: str
    value: Any = None
    factor: float | None = None

    @property
    def label(self) -> str:
        """``KEY=VALUE`` or ``KEY=xF``, as given to ``--perturb``."""
        from ..scenario.overlay import toml_value
        return f"{self.key}=x{self.factor!r}" if self.factor is not None else f"{self.key}={toml_value(self.value)}"

    def set_for(self, scenario) -> str:
        """The ``--set`` that applies this perturbation to ``scenario`` (a loaded Scenario)."""
        from ..scenario.overlay import format_set, get_value
        from ..scenario.schema import _toml_inline
        if self.factor is None:
            return format_set(self.key, self.value)
        try:
            v = get_value(scenario, self.key)
        except KeyError:
            raise TuneError(f"--perturb {self.label}: {scenario.name} has no key {self.key}") from None
        if isinstance(v, dict) and v.get("kind") == "profile":
            return f"{self.key}={_toml_inline(_scaled_profile(v, self.factor))}"
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise TuneError(f"--perturb {self.label}: {scenario.name}: {self.key} is {v!r}, not a number or "
                            "a profile a factor can scale")
        out = v * self.factor
        return format_set(self.key, round(out) if isinstance(v, int) and float(out).is_integer() else float(out))


def _scaled_profile(p: dict, f: float) -> dict:
    """A profile dict (as `scenario_to_dict` writes it) with every term scaled by ``f``: p(t) -> f p(t)."""
    out = dict(p)
    out["table"] = [[t, f * v] for t, v in p["table"]]
    out["offset"], out["amplitude"] = f * p["offset"], f * p["amplitude"]
    if "sines" in p:
        out["sines"] = [{**s, "amplitude": f * s["amplitude"]} for s in p["sines"]]
    if "chirp" in p:
        out["chirp"] = {**p["chirp"], "amplitude": f * p["chirp"]["amplitude"]}
    return out


_FACTOR = re.compile(r"x\s*([-+]?[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?)\Z")


def parse_perturb(text: str) -> list[Perturbation]:
    """``--perturb KEY=V1,V2,...`` -> one Perturbation per value.

    The values are read as `fatcosim.studies.space.parse_grid` reads a ``--grid`` (TOML values),
    and ``xF`` is a factor on the scenario's own value of KEY: ``environment.k_e=x0.8,x1.2`` (the
    whole wall stiffness profile scaled), ``sensor.delay_samples=1``.
    """
    key, values = parse_grid(text, "--perturb")
    out = []
    for v in values:
        if isinstance(v, str):
            m = _FACTOR.match(v.strip())
            if not m or not math.isfinite(float(m.group(1))):
                raise TuneError(f"--perturb {text!r}: {v!r} is neither a TOML value nor a factor xF (e.g. x0.8)")
            out.append(Perturbation(key, None, float(m.group(1))))
        else:
            out.append(Perturbation(key, v))
    return out


def _horizon_line(scen, horizons) -> str:
    """One line: each scenario's scored window and hold horizon."""
    parts = [f"{s.name}: window {s.run.t_eval:g}-{s.run.stop_time:g} s, "
             + (f"hold to {h:g} s" if h is not None else "no hold") for s, h in zip(scen, horizons)]
    return "; ".join(parts)
