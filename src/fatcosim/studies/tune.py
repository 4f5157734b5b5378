"""``fatcosim tune``: CMA-ES over scenario keys, scored on the force error of every scenario.

The search runs in the unit cube of the ``--param KEY=LO:HI[:log]`` ranges
(:mod:`fatcosim.studies.space`), with CMA-ES from the ``cma`` package. Each
generation is one batch: every candidate at every scenario, as tasks on the
engine (:mod:`fatcosim.engine.tasks`). CMA-ES starts from the first scenario's
own values of the keys. Evaluation 0, the "before", is every file as given (with
its own values; the history shows the first file's); the best is the best of the
CMA-ES evaluations, reported even when it does not beat the "before".

Objective of one candidate (lower is better):

- ``worst_max_abs_ef``: the largest max |e_f| over the scenarios (window t >= t_eval);
- ``mean_rms_ef``: the mean of their RMS e_f;
- plus ``ey_weight`` [N/mm] x the largest max |y - y_d| in mm, when given.

With a hold (``hold``: ``--hold T``, by default at least 5 scored windows past the window, see
`hold_horizon`; 0 turns it off) every run is continued to T with its own profiles, its max |e_f| and
RMS e_f are over [t_eval, T], and its value is multiplied by its growth over the hold
(`hold_metrics`: the max of |e_f| and of ||W|| over the hold's second half / its first half, each
counted when > 1). Perturbations (``perturb``: ``--perturb KEY=V1,V2``, `parse_perturb`) add
members: every scenario also at each value, one key at a time; the objective is over all members.
At the end, `run_verify`'s table (best.toml over the horizon and the perturbations) goes into
``tune.json`` and the closing lines.

A member that does not complete (diverged, crashed, timed out, failed, or no
contact in the window) makes the candidate score the penalty
``PENALTY * (1 + mean over the scenarios of the fraction of the run not reached)``,
so 1000 N to 2000 N: worse than any real force error, and still ranking a run
that failed late above one that failed early.

Files in ``DIR`` (each listed in its ``.fatcosim-owner.json`` before it is written; a
fresh tune empties only a tune folder fatcosim wrote, see
`fatcosim.engine.outdir.OwnedFolder`): ``checkpoint.json`` and ``history.csv`` after every batch
(atomically replaced); when the budget is spent ``best.toml``, ``convergence.png``,
``<scenario>_force.png`` (before/after) and, last, ``tune.json``.

The checkpoint is plain JSON data, never code: the settings, the SHA-256 of every
scenario file, and every evaluation (CMA-ES's unit-cube point, its values, its
members' metrics and its objective, floats written as JSON numbers, which
round-trip to the bit). ``--resume DIR`` replays it into a fresh CMA-ES with the
same seed and options: generation by generation ``ask()`` must propose exactly the
recorded points, each recorded objective must be the score of its recorded
members, then ``tell()`` gets the recorded objectives. Since the tune is
deterministic for a seed, the resumed tune ends exactly where an uninterrupted one
does. A checkpoint that does not verify (edited, truncated, other settings, seed
or scenario files) is refused with one line (exit 2); a ``checkpoint.pkl`` of an
older fatcosim is never unpickled.
"""

from __future__ import annotations

import csv
import datetime as _dt
import math
import hashlib
import json
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence, TextIO

import numpy as np

from ..atomic import replacing, write_atomic
from ..exits import EXIT_BUILD, EXIT_FAILED, EXIT_INPUT, EXIT_OK
from .space import SpaceError, parse_grid, parse_range
from .sweep import SweepError

__all__ = ["PENALTY", "OBJECTIVES", "TuneError", "Perturbation", "parse_perturb", "hold_horizon", "hold_metrics",
           "score", "run_tune", "run_verify", "CHECKPOINT"]

#: The score of a candidate whose members all failed at t = 0 is 2 x this [N].
PENALTY = 1000.0
OBJECTIVES = ("worst_max_abs_ef", "mean_rms_ef")
CHECKPOINT = "checkpoint.json"
_OLD_CHECKPOINT = "checkpoint.pkl"  # fatcosim before checkpoint version 2: never loaded
_VERSION = 3  # 3: the settings record hold and perturb
_KEPT = ("status", "reason", "max_abs_ef", "rms_ef", "max_abs_ef_contact", "max_abs_ey", "t_fail",
         "steps", "planned_steps", "t_max_abs_ef")
#: The default hold horizon is at least this many scored windows past the window's end.
HOLD_WINDOWS = 5


class TuneError(SweepError):
    """Bad input for a tune (one line, exit status 2)."""


class _Halt(Exception):
    """A batch that cannot count: the command was stopped (SIGINT/SIGTERM) or the engine lost runs."""


def score(members: Sequence[dict], objective: str = "worst_max_abs_ef", ey_weight: float = 0.0) -> float:
    """The objective of one candidate from its members' metrics (see the module docstring)."""
    if objective not in OBJECTIVES:
        raise TuneError(f"unknown objective {objective!r} ({', '.join(OBJECTIVES)})")
    metric = "max_abs_ef" if objective == "worst_max_abs_ef" else "rms_ef"
    missing = []
    for m in members:
        v = m.get(metric)
        if m.get("status") != "complete" or v is None or not math.isfinite(v):
            planned = m.get("planned_steps") or 0
            frac = min(1.0, (m.get("steps") or 0) / planned) if planned else 0.0
            missing.append(1.0 - frac if m.get("status") != "complete" else 0.0)
    if missing:
        return PENALTY * (1.0 + sum(missing) / len(members))
    vals = [_held(m, m[metric]) for m in members]
    out = max(vals) if objective == "worst_max_abs_ef" else sum(vals) / len(vals)
    if ey_weight:
        out += ey_weight * 1e3 * max((m.get("max_abs_ey") or 0.0) for m in members)
    return float(out)


def _held(m: dict, v: float) -> float:
    """A member's metric times its growth factors over the hold (1 without a hold), at most PENALTY."""
    g = max(1.0, m.get("growth_ef") or 1.0) * max(1.0, m.get("growth_w") or 1.0)
    return min(PENALTY, v * g) if g > 1.0 else v


# --------------------------------------------------------------------------- hold and perturbations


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


def _default_fmu_ready(scen, stream) -> bool:
    """The default plant FMU is built if a scenario runs on it; False after the one-line build
    error on ``stream`` (the command then exits 3)."""
    if any(s.plant.fmu is None for s in scen):
        from ..plant.build import ensure_fmu_or_report
        return ensure_fmu_or_report(stream) is not None
    return True


# --------------------------------------------------------------------------- files


def _atomic_bytes(path: Path, data: bytes) -> None:
    write_atomic(path, data, path.with_name(path.name + ".tmp"), fsync=True)


def _write_history(path: Path, keys: list[str], names: list[str], history: list[dict], hold: bool = False) -> None:
    held = ("max_abs_ef_window", "growth_ef", "growth_w") if hold else ()
    header = ["evaluation", "batch", *keys, "objective", "status", *(f"{n}:max_abs_ef" for n in names),
              *(f"{n}:rms_ef" for n in names), *(f"{n}:status" for n in names),
              *(f"{n}:{k}" for k in held for n in names)]
    with replacing(path, path.with_name(path.name + ".tmp")) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for h in history:
            mem = h["members"]

            def cell(v):
                return "" if v is None else (repr(v) if isinstance(v, float) else v)
            w.writerow([h["evaluation"], h["batch"], *(repr(h["values"][k]) for k in keys), repr(h["objective"]),
                        h["status"], *(cell(mem[n].get("max_abs_ef")) for n in names),
                        *(cell(mem[n].get("rms_ef")) for n in names), *(mem[n].get("status") for n in names),
                        *(cell(mem[n].get(k)) for k in held for n in names)])


# --------------------------------------------------------------------------- checkpoint

#: What the checkpoint holds of a tune's state (the live CMA-ES object is rebuilt by replaying).
_SAVED = ("version", "config", "inputs", "popsize", "n_gen", "generation", "history", "done", "started",
          "command", "stop")


def _sha256_file(path: str | Path) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def _sha256_data(data: dict) -> str:
    # key order is kept (not sorted): JSON objects load in the order written, and the order of a
    # candidate's members is the order its score was computed in
    return hashlib.sha256(json.dumps(data).encode()).hexdigest()


def _write_checkpoint(path: Path, state: dict) -> None:
    """Replace ``path`` atomically with the JSON checkpoint of ``state`` and the SHA-256 of its content."""
    data = {k: state[k] for k in _SAVED}
    data["sha256"] = _sha256_data(data)
    _atomic_bytes(path, (json.dumps(data, indent=1) + "\n").encode())


def _read_checkpoint(out: Path) -> dict:
    """The verified content of ``out/checkpoint.json`` (version and SHA-256), or a one-line TuneError.

    A folder with only an older fatcosim's ``checkpoint.pkl`` is refused; the pickle is never opened.
    """
    path = out / CHECKPOINT
    if not path.is_file():
        if (out / _OLD_CHECKPOINT).exists():
            raise TuneError(f"{out / _OLD_CHECKPOINT}: a checkpoint of an older fatcosim (pickle) is not loaded "
                            "(a pickle can run code); start the tune again")
        raise TuneError(f"{out}: no {CHECKPOINT} to resume from")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        msg = " ".join(str(getattr(exc, "strerror", None) or exc).split())
        raise TuneError(f"{path}: unreadable checkpoint: {type(exc).__name__}: {msg}") from None
    if not isinstance(data, dict):
        raise TuneError(f"{path}: not a fatcosim tune checkpoint (no JSON object)")
    if data.get("version") != _VERSION:
        raise TuneError(f"{path}: checkpoint version {data.get('version')!r}, expected {_VERSION}")
    digest = data.pop("sha256", None)
    if digest != _sha256_data(data):
        raise TuneError(f"{path}: the content does not match its sha256 (the file was edited or damaged)")
    missing = [k for k in _SAVED if k not in data]
    if missing:
        raise TuneError(f"{path}: malformed checkpoint: no {', '.join(missing)}")
    cfg = data["config"]
    types = {"files": list, "params": list, "objective": str, "ey_weight": (int, float), "budget": int,
             "seed": int, "popsize": (int, type(None)), "sigma0": (int, float), "sets": list,
             "fmu": (str, type(None)), "hold": (int, float, type(None)), "perturb": list}
    if not isinstance(cfg, dict) or set(cfg) != set(types):
        raise TuneError(f"{path}: malformed checkpoint: the settings are not {', '.join(types)}")
    for k, t in types.items():
        v = cfg[k]
        if not isinstance(v, t) or isinstance(v, bool) or (
                isinstance(v, list) and not all(isinstance(e, str) for e in v)):
            raise TuneError(f"{path}: malformed checkpoint: setting {k} = {v!r}")
    if (not cfg["files"] or cfg["objective"] not in OBJECTIVES or not isinstance(data["inputs"], dict)
            or not isinstance(data["history"], list) or not data["history"]):
        raise TuneError(f"{path}: malformed checkpoint: no files, objective, inputs or evaluations")
    return data


def _verify_inputs(path: Path, state: dict) -> None:
    """Every scenario file of the tune still has the SHA-256 the checkpoint recorded."""
    for f in state["config"]["files"]:
        now = _sha256_file(f)
        if now is None:
            raise TuneError(f"{path}: scenario file {f} of this tune cannot be read")
        if now != state["inputs"].get(f):
            raise TuneError(f"{path}: scenario file {f} changed since the tune started (sha256 differs)")


def _replay(path: Path, state: dict, es, ranges, x0_values: dict) -> None:
    """Feed the checkpoint's generations into the fresh ``es`` (same seed and options), verifying them.

    Generation by generation, ``es.ask()`` must propose exactly (to the bit) the recorded unit-cube
    points, their values must be the recorded ones, and each recorded objective and status must be
    the ones of its recorded members; then ``es.tell()`` gets the recorded objectives. Anything else
    is a one-line TuneError naming the checkpoint and what did not match.
    """
    cfg, hist = state["config"], state["history"]
    obj, w, pop = cfg["objective"], cfg["ey_weight"], es.popsize
    gen = state["generation"]
    if state["popsize"] != pop:
        raise TuneError(f"{path}: population {state['popsize']}, but these settings give {pop}")
    if state["n_gen"] != max(1, cfg["budget"] // pop):
        raise TuneError(f"{path}: {state['n_gen']} planned generation(s), but the budget gives "
                        f"{max(1, cfg['budget'] // pop)}")
    if not (isinstance(gen, int) and 0 <= gen <= state["n_gen"]) or len(hist) != 1 + gen * pop:
        raise TuneError(f"{path}: {len(hist)} evaluation(s) recorded, but generation {gen} of population "
                        f"{pop} needs {1 + gen * pop if isinstance(gen, int) else '?'} (truncated or edited)")
    for i, h in enumerate(hist):
        batch = 0 if i == 0 else 1 + (i - 1) // pop
        if h["evaluation"] != i or h["batch"] != batch:
            raise TuneError(f"{path}: evaluation {i}: recorded as evaluation {h['evaluation']} of batch "
                            f"{h['batch']}, expected batch {batch}")
        members = list(h["members"].values())
        if h["objective"] != score(members, obj, w) or h["status"] != _worst(h["members"]):
            raise TuneError(f"{path}: evaluation {i}: the objective or status is not the one of its members")
    if hist[0]["values"] != x0_values:
        raise TuneError(f"{path}: evaluation 0: its values are not the first scenario's own values "
                        f"({x0_values})")
    for g in range(1, gen + 1):
        if es.stop():
            raise TuneError(f"{path}: generation {g}: recorded, but CMA-ES with these settings stops before it")
        X = es.ask()
        rec = hist[1 + (g - 1) * pop:1 + g * pop]
        for x, h in zip(X, rec):
            values = {r.key: r.value(u) for r, u in zip(ranges, x)}
            if [float(u) for u in x] != h["point"] or values != h["values"]:
                raise TuneError(f"{path}: evaluation {h['evaluation']}: not the point CMA-ES proposes with seed "
                                f"{cfg['seed']} and these settings (the file was edited, or the settings differ)")
        es.tell(X, [h["objective"] for h in rec])


# --------------------------------------------------------------------------- evaluation


def _load(files, sets):
    from ..scenario.schema import ScenarioError, load_scenario
    out = []
    for f in files:
        try:
            out.append(load_scenario(f, sets))
        except ScenarioError as exc:
            out.append(exc)
    return out


def _plan(scen, perturbs) -> list[tuple[int, str, "Perturbation | None"]]:
    """The members of one evaluation: (scenario index, member name, perturbation or None), every
    scenario as given first, then at each perturbation (``NAME@KEY=VALUE``); a perturbation that
    leaves a scenario's value as it is (``sensor.delay_samples=0`` on a file without delay, ``x1``)
    is not run twice."""
    from ..scenario.overlay import get_value
    plan = []
    for i, s in enumerate(scen):
        plan.append((i, s.name, None))
        for p in perturbs:
            p.set_for(s)  # a key the scenario lacks, or a factor on a non-number: TuneError now
            if p.factor == 1.0:
                continue
            if p.factor is None:
                try:
                    if get_value(s, p.key) == p.value:
                        continue
                except KeyError:
                    pass
            plan.append((i, f"{s.name}@{p.label}", p))
    return plan


def _evaluate(engine, files, plan, horizons, base_sets, candidates, first_index, keep_samples=False, stop=None):
    """Every candidate (dict key -> value) at every member of ``plan`` (`_plan`), each continued to
    its scenario's hold horizon (``horizons[i]``, None: the file's stop_time); returns (members per
    candidate, columns).

    Raises `_Halt` when ``stop`` (the command's StopSignals) was triggered or the engine lost runs:
    that batch is not told to CMA-ES (the checkpoint of the last whole batch stays)."""
    from ..engine.tasks import RunSpec
    from ..scenario.overlay import format_set
    from ..scenario.schema import ScenarioError, load_scenario

    specs, members, columns, windows = [], [], {}, {}
    for j, values in enumerate(candidates):
        sets = list(base_sets) + [format_set(k, v) for k, v in values.items()]
        loaded = _load(files, sets)
        mem = {}
        for i, name, p in plan:
            s = loaded[i]
            extra = []
            try:
                if isinstance(s, Exception):  # a value the loader refuses: the member failed
                    raise s
                if p is not None:
                    extra.append(p.set_for(s))
                if horizons[i] is not None:
                    extra.append(f"run.stop_time={horizons[i]!r}")
                run = load_scenario(files[i], sets + extra) if extra else s
            except (ScenarioError, TuneError) as exc:
                mem[name] = {"status": "failed", "reason": str(exc), "steps": 0, "planned_steps": 0}
                continue
            mem[name] = None
            windows[(j, name)] = (s.run.t_eval, s.run.stop_time, horizons[i])
            specs.append(RunSpec(run, f"{first_index + j}/{name}", keep_samples or horizons[i] is not None))
        members.append(mem)
    for o in engine.run_many(specs, stop=stop):
        if o.status == "lost":
            raise _Halt(engine.lost or "the engine lost runs")
        idx, name = o.label.split("/", 1)
        j = int(idx) - first_index
        m = {k: o.metrics.get(k) for k in _KEPT}
        m["status"] = o.status
        t_eval, window_end, t_end = windows[(j, name)]
        if t_end is not None:
            if o.columns is not None:
                m.update(hold_metrics(o.columns, t_eval, window_end, t_end))
            else:
                m.update(max_abs_ef_window=None, hold_end=t_end, growth_ef=None, growth_w=None)
        members[j][name] = m
        if keep_samples and o.columns is not None:
            columns[(j, name)] = o.columns
    if stop is not None and stop.signum is not None:
        raise _Halt(stop.name)
    return members, columns


def _best(history: list[dict]) -> dict:
    """The best CMA-ES evaluation (the first of equal ones); evaluation 0, the files as given, is the
    "before" and is not a candidate (with several files it is no single point of the space)."""
    return min(history[1:] or history, key=lambda h: h["objective"])


def _worst(members: dict) -> str:
    """The first member's status that is not "complete", or "complete"."""
    for m in members.values():
        if m["status"] != "complete":
            return m["status"]
    return "complete"


def _record(history, index, batch, values, members, objective, ey_weight, point=None):
    h = {"evaluation": index, "batch": batch, "values": dict(values), "members": members,
         "objective": score(list(members.values()), objective, ey_weight), "status": _worst(members),
         "point": None if point is None else [float(u) for u in point]}
    history.append(h)
    return h


# --------------------------------------------------------------------------- figures


def convergence_figure(history: list[dict], objective: str):
    """Every evaluation's objective and the best so far, against the evaluation number."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.5), layout="tight")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ev = np.array([h["evaluation"] for h in history])
    val = np.array([h["objective"] for h in history])
    ok = val < PENALTY
    ax.plot(ev[ok], val[ok], ".", color="C0", markersize=4, label="evaluation")
    if (~ok).any():
        ax.plot(ev[~ok], np.full((~ok).sum(), 1.0), "x", color="C3", markersize=5,
                transform=ax.get_xaxis_transform(), label=f"penalised ({(~ok).sum()}: a member failed), top edge")
    best = np.minimum.accumulate(val)
    good = best < PENALTY
    ax.step(ev[good], best[good], where="post", color="k", label="best so far")
    ax.set_yscale("log")
    ax.set_xlabel("evaluation (0 = the scenario's own values)")
    ax.set_ylabel(objective.replace("_", " ") + " [N]")
    ax.grid(True, which="both", alpha=0.4)
    ax.legend(fontsize="small")
    return fig


def before_after_figure(name: str, before: dict, after: dict, t_eval: float, mb: dict, ma: dict):
    """f_e and f_d, and e_f, before (the scenario's own values) and after (the best point)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 6.5), layout="tight")
    FigureCanvasAgg(fig)
    ax_f, ax_e = fig.subplots(2, 1, sharex=True)

    def lab(which, m):
        v = m.get("max_abs_ef")
        return f"{which}: max |e_f| = {v:.4g} N" if v is not None else f"{which}: {m.get('status')}"
    for cols, style, color, which, m in ((before, "-", "C1", "before", mb), (after, "-", "C0", "after", ma)):
        if cols is None or not len(cols["time"]):
            continue
        ax_f.plot(cols["time"], cols["f_e"], style, color=color, label=f"f_e {which}")
        ax_e.plot(cols["time"], cols["e_f"], style, color=color, label=lab(which, m))
    ref = after if after is not None and len(after["time"]) else before
    ax_f.plot(ref["time"], ref["f_d"], "--", color="k", label="f_d")
    ax_e.axvspan(t_eval, float(ref["time"][-1]), color="0.92")
    ax_e.axhline(0.0, color="0.5", linewidth=0.8)
    ax_e.axhspan(-0.1, 0.1, color="C2", alpha=0.15, label="|e_f| < 0.1 N")
    win = [c["e_f"][(c["time"] >= t_eval) & np.isfinite(c["e_f"])] for c in (before, after)
           if c is not None and len(c["time"])]
    lim = max([float(np.max(np.abs(w))) for w in win if w.size] + [0.12])
    ax_e.set_ylim(-1.15 * lim, 1.15 * lim)
    ax_f.set_ylabel("force [N]")
    ax_e.set_ylabel("e_f [N]")
    ax_e.set_xlabel("time [s]")
    for ax in (ax_f, ax_e):
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize="small", loc="best")
    fig.suptitle(f"{name}: before and after tuning")
    return fig


# --------------------------------------------------------------------------- driver


def _config(files, params, objective, ey_weight, budget, seed, popsize, sigma0, sets, fmu, hold, perturb) -> dict:
    return {"files": [str(f) for f in files], "params": [r.text() for r in params], "objective": objective,
            "ey_weight": float(ey_weight), "budget": int(budget), "seed": int(seed),
            "popsize": popsize, "sigma0": float(sigma0), "sets": list(sets), "fmu": str(fmu) if fmu else None,
            "hold": None if hold is None else float(hold), "perturb": list(perturb)}


def run_tune(files: Sequence[str | Path] = (), out: str | Path = "tune", **options) -> int:
    """Tune, or carry on a tune (``resume=DIR``); ``options`` are the keywords of `_tune` (``params``,
    ``objective``, ``budget``, ``seed``, ...); see the module docstring.

    SIGINT and SIGTERM are recorded from the start, never fatal
    (`fatcosim.engine.interrupt.StopSignals`): the runs in progress are interrupted, the batch
    they belong to is not counted (the checkpoint of the last whole batch stays, for
    ``--resume``), and the exit status is 130 / 143.
    """
    from ..engine.interrupt import StopSignals
    from ..engine.outdir import run_locked

    with StopSignals() as stop:  # a resumed tune writes into its --resume folder
        status = run_locked(options.get("resume") or out, options.get("stream"),
                            lambda: _tune(files, out, stop=stop, **options))
    return stop.exit_status or status


def _tune(files: Sequence[str | Path] = (), out: str | Path = "tune", *, params: Sequence[str] = (),
          objective: str = "worst_max_abs_ef", ey_weight: float = 0.0, budget: int = 400, seed: int = 0,
          popsize: int | None = None, sigma0: float = 0.25, sets: Sequence[str] = (),
          jobs: int | None = None, scheduler: str | None = None, resume: str | Path | None = None,
          fmu: str | Path | None = None, command: str = "", stream: TextIO | None = None,
          hold: float | None = None, perturb: Sequence[str] | None = None, stop=None) -> int:
    """Tune, or carry on a tune (``resume=DIR``); `run_tune` does it under a ``stop``
    (`fatcosim.engine.interrupt.StopSignals`).

    Returns
    -------
    int
        0 done; 1 done, but the best point still has a member that did not complete;
        2 bad input; 3 the FMU build failed; 130 / 143 stopped by SIGINT / SIGTERM (the
        checkpoint of the last finished batch is kept); 1 also when the engine lost runs (the
        same checkpoint, one line on ``stream``).
    """
    from ..imports import import_cma
    cma = import_cma()  # without scipy and pyplot (issue 24: 2-4 s of the tune)

    from ..engine.interrupt import StopSignals
    from ..engine.tasks import Engine, EngineError

    stop = stop or StopSignals()  # (not entered: records nothing unless the caller's)
    from ..scenario.overlay import get_value

    stream = stream or sys.stderr
    t_start = time.perf_counter()
    state = None
    try:
        if resume is not None:
            out = Path(resume)
            state = _read_checkpoint(out)
            cfg = state["config"]
            if hold is not None and float(hold) != cfg["hold"]:
                raise TuneError(f"{out / CHECKPOINT}: this tune was run with --hold "
                                f"{'(default)' if cfg['hold'] is None else cfg['hold']}, not {hold}; a resume "
                                "keeps the tune's settings")
            if perturb and list(perturb) != cfg["perturb"]:
                raise TuneError(f"{out / CHECKPOINT}: this tune was run with --perturb "
                                f"{' '.join(cfg['perturb']) or '(none)'}, not {' '.join(perturb)}; a resume "
                                "keeps the tune's settings")
            if state.get("done"):
                print(f"{out}: this tune is already complete (tune.json); nothing to resume", file=stream)
                return EXIT_OK
            _verify_inputs(out / CHECKPOINT, state)
        else:
            if not files:
                raise TuneError("no scenario files given")
            if not params:
                raise TuneError("nothing to tune: give --param KEY=LO:HI[:log]")
            if budget < 1:
                raise TuneError(f"--budget must be >= 1, got {budget}")
            if not 0 < sigma0 <= 0.5:
                raise TuneError(f"--sigma0 must be in (0, 0.5] (the ranges are the unit cube), got {sigma0}")
            if popsize is not None and popsize < 2:
                raise TuneError(f"--popsize must be >= 2, got {popsize}")
            if objective not in OBJECTIVES:
                raise TuneError(f"unknown objective {objective!r}")
            ranges = [parse_range(p) for p in params]
            keys = [r.key for r in ranges]
            if len(keys) < 2:
                raise TuneError("CMA-ES needs at least two --param keys; for one key, `fatcosim sweep "
                                "--grid KEY=...` (or --random with --samples) maps it fully")
            if len(set(keys)) != len(keys):
                raise TuneError("a key is given twice in --param")
            if hold is not None and (not math.isfinite(float(hold)) or float(hold) < 0):
                raise TuneError(f"--hold must be 0 (off) or an end time in s, got {hold}")
            cfg = _config(files, ranges, objective, ey_weight, budget, seed, popsize, sigma0, sets, fmu, hold,
                          perturb or ())
        files = cfg["files"]
        ranges = [parse_range(p) for p in cfg["params"]]
        keys = [r.key for r in ranges]
        base_sets = list(cfg["sets"]) + ([f"plant.fmu={cfg['fmu']}"] if cfg["fmu"] else [])
        scen = _load(files, base_sets)
        bad = [s for s in scen if isinstance(s, Exception)]
        if bad:
            raise TuneError(str(bad[0]))
        names = [s.name for s in scen]
        if len(set(names)) != len(names):
            raise TuneError("two scenario files have the same name")
        perturbs = [p for text in cfg["perturb"] for p in parse_perturb(text)]
        plan = _plan(scen, perturbs)
        member_names = [n for _, n, _ in plan]
        if len(set(member_names)) != len(member_names):
            raise TuneError("a --perturb value is given twice")
        horizons = [hold_horizon(s.run, cfg["hold"]) for s in scen]
        x0_values = {}
        for r in ranges:
            try:
                v = get_value(scen[0], r.key)
            except KeyError:
                raise TuneError(f"{files[0]}: {r.key}: no such scenario key (a pair element is KEY[0] or "
                                "KEY[1])") from None
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise TuneError(f"{files[0]}: {r.key}: not a number ({v!r}); tune pairs per element, KEY[0], KEY[1]")
            x0_values[r.key] = float(v)
        # every key must be settable on every scenario (validated with the mid-range point)
        probe = _load(files, base_sets + [f"{r.key}={r.value(0.5)!r}" for r in ranges])
        bad = [s for s in probe if isinstance(s, Exception)]
        if bad:
            raise TuneError(str(bad[0]))
        # a fresh CMA-ES with the tune's seed and options; a resumed tune replays its checkpoint into it
        np.random.seed(cfg["seed"] + 1)
        x0 = [min(0.999, max(0.001, r.unit(x0_values[r.key]))) for r in ranges]
        opts = {"bounds": [0.0, 1.0], "seed": cfg["seed"] + 1, "verbose": -9, "verb_log": 0,
                "verb_disp": 0, "verb_filenameprefix": str(Path(out) / "cma_"), "maxfevals": 10 ** 9}
        if cfg["popsize"]:
            opts["popsize"] = cfg["popsize"]
        es = cma.CMAEvolutionStrategy(x0, cfg["sigma0"], opts)
        if state is not None:
            try:
                _replay(out / CHECKPOINT, state, es, ranges, x0_values)
            except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
                raise TuneError(f"{out / CHECKPOINT}: malformed checkpoint: {type(exc).__name__}: {exc}") from None
            state["es"] = es
    except (TuneError, SpaceError, SweepError) as exc:
        print(f"error: {exc}", file=stream)
        return EXIT_INPUT
    if not _default_fmu_ready(scen, stream):
        return EXIT_BUILD
    from ..engine.outdir import OutputError, OwnedFolder, write_failure
    out = Path(out)
    obj, w = cfg["objective"], cfg["ey_weight"]
    try:  # a fresh tune replaces a previous tune's files (all listed in its marker); nothing else
        owned = OwnedFolder(out, "tune", resume=state is not None)
        # every file a tune writes, listed before any is written (a listed file not written is fine)
        owned.claim(*(n + t for n in (CHECKPOINT, "history.csv", "best.toml", "tune.json") for t in ("", ".tmp")),
                    "convergence.png", *(f"{n}_force.png" for n in names))
        if state is not None:
            (out / "tune.json").unlink(missing_ok=True)
    except OutputError as exc:
        print(f"error: {exc}", file=stream)
        return EXIT_INPUT
    except OSError as exc:
        print(f"error: {out}: cannot write the tune here: {exc.strerror or exc}", file=stream)
        return EXIT_INPUT

    def save_checkpoint(st):
        _write_checkpoint(out / CHECKPOINT, st)
        _write_history(out / "history.csv", keys, member_names, st["history"], any(h is not None for h in horizons))

    engine_info: dict = {}
    try:
        with Engine(jobs=jobs, scheduler=scheduler, stream=stream) as engine:
            stop.on_stop = engine.interrupt
            engine_info = dict(engine.info)
            if state is None:
                n_gen = max(1, cfg["budget"] // es.popsize)
                print(f"fatcosim tune: {len(keys)} key(s), {len(files)} scenario(s) x {len(plan) // len(files)} "
                      f"condition(s) ({len(plan)} members), CMA-ES population "
                      f"{es.popsize} x {n_gen} generation(s) = {es.popsize * n_gen} evaluation(s) "
                      f"({es.popsize * n_gen * len(plan)} runs) -> {out}/", file=stream, flush=True)
                print("  " + _horizon_line(scen, horizons), file=stream, flush=True)
                # evaluation 0, the "before": every file as given (its own values of the keys)
                members, _ = _evaluate(engine, files, plan, horizons, base_sets, [{}], 0, stop=stop)
                history: list[dict] = []
                h = _record(history, 0, 0, x0_values, members[0], obj, w)
                print(f"[before] {obj} = {h['objective']:.4g} N ({h['status']})", file=stream, flush=True)
                inputs = {f: _sha256_file(f) for f in files}
                state = {"version": _VERSION, "config": cfg, "inputs": inputs, "es": es, "popsize": es.popsize,
                         "generation": 0, "n_gen": n_gen, "history": history, "done": False,
                         "started": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
                         "command": command, "stop": None}
                save_checkpoint(state)
            else:
                print(f"fatcosim tune: resuming {out}/ at generation {state['generation'] + 1} of "
                      f"{state['n_gen']} ({len(state['history'])} evaluation(s) done)", file=stream, flush=True)
            history = state["history"]
            while state["generation"] < state["n_gen"] and not es.stop():
                g = state["generation"] + 1
                X = es.ask()
                cands = [{r.key: r.value(u) for r, u in zip(ranges, x)} for x in X]
                first = len(history)
                members, _ = _evaluate(engine, files, plan, horizons, base_sets, cands, first, stop=stop)
                vals = [_record(history, first + j, g, c, m, obj, w, x)["objective"]
                        for j, (c, m, x) in enumerate(zip(cands, members, X))]
                es.tell(X, vals)
                state.update(generation=g)
                save_checkpoint(state)
                best = _best(history)
                print(f"[generation {g}/{state['n_gen']}] batch best {min(vals):.4g} N, best so far "
                      f"{best['objective']:.4g} N (evaluation {best['evaluation']}), "
                      f"{sum(v >= PENALTY for v in vals)} penalised, {time.perf_counter() - t_start:.1f} s",
                      file=stream, flush=True)
            if state["generation"] < state["n_gen"]:
                state["stop"] = {k: (v if isinstance(v, (int, float, str)) else str(v))
                                 for k, v in dict(es.stop()).items()}
            # the final runs: before and after with their samples, for tune.json and the figures
            best = _best(history)
            members, cols = _evaluate(engine, files, plan, horizons, base_sets, [{}, best["values"]], 0, keep_samples=True,
                                      stop=stop)
            if any(h is not None for h in horizons):
                verify = (members[1], horizons)  # the final "after" runs are the verification
            else:  # a tune without hold: the verification runs over the default horizon
                vh = [hold_horizon(s.run, None) for s in scen]
                vm, _ = _evaluate(engine, files, plan, vh, base_sets, [best["values"]], 0, stop=stop)
                verify = (vm[0], vh)
    except _Halt as exc:
        head = f"{stop.name}: stopped" if stop.signum is not None else f"error: {exc}"
        print(f"{head}; the checkpoint of the last finished batch is in {out / CHECKPOINT}; carry on with: "
              f"fatcosim tune --resume {out}" if (out / CHECKPOINT).is_file() else f"{head}; nothing to resume",
              file=stream)
        return stop.exit_status or EXIT_FAILED
    except EngineError as exc:
        print(f"error: {exc}" if stop.signum is None else f"{stop.name}: no run started", file=stream)
        return stop.exit_status or EXIT_INPUT
    except OSError as exc:  # a full disk: one line; the last checkpoint written whole stays
        print(write_failure(str(out), exc, f"no tune.json written; resume with: fatcosim tune --resume {out}"),
              file=stream)
        return EXIT_FAILED
    try:
        return _finish(out, state, ranges, keys, names, scen, members, cols, best, engine_info, t_start, stream,
                       plan, horizons, verify)
    except OSError as exc:
        print(write_failure(str(out), exc, f"no tune.json written; resume with: fatcosim tune --resume {out}"),
              file=stream)
        return EXIT_FAILED


def _finish(out, state, ranges, keys, names, scen, members, cols, best, engine_info, t_start, stream,
            plan, horizons, verify) -> int:
    from ..scenario.overlay import write_overlay
    from .plots import save

    cfg, history = state["config"], state["history"]
    obj, w = cfg["objective"], cfg["ey_weight"]
    before = history[0]
    after_score = score(list(members[1].values()), obj, w)
    figures = []
    try:
        save(convergence_figure(history, obj), out / "convergence.png")
        figures.append("convergence.png")
        for s in scen:
            fig = before_after_figure(s.name, cols.get((0, s.name)), cols.get((1, s.name)), s.run.t_eval,
                                      members[0][s.name], members[1][s.name])
            save(fig, out / f"{s.name}_force.png")
            figures.append(f"{s.name}_force.png")
    except Exception as exc:  # a figure must not cost the tune
        print(f"warning: figure left out: {type(exc).__name__}: {exc}", file=stream)
    header = [f"fatcosim tune: best of {len(history)} evaluation(s), {obj} = {best['objective']:.6g} N "
              f"(before: {before['objective']:.6g} N)",
              "scenarios: " + ", ".join(names),
              "apply with: fatcosim run SCENARIO.toml --params best.toml (the same as these --set's)"]
    write_overlay(out / "best.toml", best["values"], header)
    summary = {
        "complete": True, "objective": obj, "ey_weight": w,
        "best": {"value": best["objective"], "evaluation": best["evaluation"], "values": best["values"],
                 "rerun_value": after_score},
        "before": {"value": before["objective"], "values": before["values"]},
        "scenarios": {n: {"before": members[0][n], "after": members[1][n]} for _, n, _ in plan},
        "horizons": {s.name: h for s, h in zip(scen, horizons)},
        "verify": _verify_summary(plan, scen, *verify, cfg["perturb"]),
        "evaluations": len(history), "generations": state["generation"], "planned_generations": state["n_gen"],
        "popsize": state["popsize"], "penalised": sum(1 for h in history if h["objective"] >= PENALTY),
        "stopped_early": state.get("stop"), "config": cfg, "command": state.get("command"),
        "started": state.get("started"), "engine": engine_info, "figures": figures,
        "wall_s_last_session": time.perf_counter() - t_start,
    }
    state["done"] = True
    _write_checkpoint(out / CHECKPOINT, state)
    from .sweep import _write_json
    _write_json(out / "tune.json", summary)
    print(f"best {obj} = {best['objective']:.4g} N (before {before['objective']:.4g} N) at evaluation "
          f"{best['evaluation']}: " + ", ".join(f"{k} = {v:.5g}" for k, v in best["values"].items()), file=stream)
    for n in names:
        b, a = members[0][n], members[1][n]

        def f(m):
            return f"{m['max_abs_ef']:.4f} N" if m.get("max_abs_ef") is not None else m.get("status")
        print(f"  {n}: max |e_f| {f(b)} -> {f(a)}", file=stream)
    print(f"wrote {out / 'best.toml'}, {out / 'tune.json'}", file=stream)
    _print_verify(summary["verify"], stream)
    return EXIT_OK if all(m["status"] == "complete" for m in members[1].values()) else EXIT_FAILED


# --------------------------------------------------------------------------- verify

#: The force error a verified set is held to (the paper's 0.1 N) [N].
HOLD_LIMIT = 0.1


def _verify_summary(plan, scen, members: dict, horizons, perturb: Sequence[str]) -> dict:
    """The verification table of one gain set: a row per member (scenario x condition) with its
    scored window's and its whole horizon's max |e_f|, its growth over the hold, its status."""
    rows = []
    for i, name, p in plan:
        m, s = members[name], scen[i]
        rows.append({"member": name, "scenario": s.name, "condition": "as given" if p is None else p.label,
                     "t_eval": s.run.t_eval, "window_end": s.run.stop_time,
                     "horizon_end": horizons[i] if horizons[i] is not None else s.run.stop_time,
                     "max_abs_ef_window": m.get("max_abs_ef_window", m.get("max_abs_ef")),
                     "max_abs_ef": m.get("max_abs_ef"), "growth_ef": m.get("growth_ef"),
                     "growth_w": m.get("growth_w"), "status": m.get("status"), "t_fail": m.get("t_fail"),
                     "holds": bool(m.get("status") == "complete" and m.get("max_abs_ef") is not None
                                   and m["max_abs_ef"] < HOLD_LIMIT)})
    vals = [r["max_abs_ef"] if r["status"] == "complete" and r["max_abs_ef"] is not None else math.inf
            for r in rows]
    worst = max(range(len(rows)), key=lambda k: vals[k])
    return {"limit": HOLD_LIMIT, "perturb": list(perturb), "rows": rows,
            "holds": all(r["holds"] for r in rows),
            "worst": {"member": rows[worst]["member"], "max_abs_ef": rows[worst]["max_abs_ef"],
                      "status": rows[worst]["status"]}}


def _print_verify(v: dict, stream) -> None:
    """The verification table as the command's closing lines."""
    def num(x, fmt):
        return "-" if x is None else (fmt.format(x) if math.isfinite(x) else "inf")
    rows = v["rows"]
    width = max(len(r["member"]) for r in rows)
    print(f"verify: max |e_f| [N] of best.toml in its scored window and over the whole horizon "
          f"(t >= t_eval), growth = max over the hold's second half / its first half", file=stream)
    print(f"  {'member':<{width}}  {'window':>14}  {'horizon':>16}  {'growth e_f':>10}  {'growth W':>8}  status",
          file=stream)
    for r in rows:
        win = f"{num(r['max_abs_ef_window'], '{:.4f}')} ({r['window_end']:g} s)"
        hor = f"{num(r['max_abs_ef'], '{:.4f}')} ({r['horizon_end']:g} s)"
        st = r["status"] + (f" at {r['t_fail']:.3f} s" if r["status"] != "complete" and r.get("t_fail") else "")
        print(f"  {r['member']:<{width}}  {win:>14}  {hor:>16}  {num(r['growth_ef'], '{:.3f}'):>10}  "
              f"{num(r['growth_w'], '{:.3f}'):>8}  {st}", file=stream)
    w = v["worst"]
    verdict = "holds" if v["holds"] else "does NOT hold"
    print(f"verify: best.toml {verdict} max |e_f| < {v['limit']:g} N over every horizon and condition; worst "
          f"{num(w['max_abs_ef'], '{:.4f}')} N ({w['member']}, {w['status']})", file=stream)


def run_verify(out: str | Path, *, hold: float | None = None, perturb: Sequence[str] | None = None,
               jobs: int | None = None, scheduler: str | None = None, stream: TextIO | None = None) -> int:
    """``fatcosim tune --verify DIR``: rerun ``DIR/best.toml`` over the hold horizon and the perturbations.

    Parameters
    ----------
    out : str or Path
        A finished tune's folder (``tune.json`` and ``best.toml``).
    hold, perturb
        The horizon and perturbations (``--hold``, ``--perturb``); by default the tune's own (its
        default horizon when the tune had none).
    jobs, scheduler, stream
        The engine's options; where the lines go (stderr).

    Returns
    -------
    int
        0 every member completed (the table, in ``tune.json``'s ``verify`` and on ``stream``, says
        whether the set holds); 1 a member did not complete; 2 bad input; 130 / 143 stopped.
    """
    from ..engine.interrupt import StopSignals
    from ..engine.tasks import Engine, EngineError
    from ..scenario.overlay import read_overlay
    from .sweep import _write_json

    stream = stream or sys.stderr
    out = Path(out)
    with StopSignals() as stop:
        try:
            try:
                summary = json.loads((out / "tune.json").read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, ValueError) as exc:
                raise TuneError(f"{out / 'tune.json'}: no finished tune to verify "
                                f"({type(exc).__name__}: {getattr(exc, 'strerror', None) or exc})") from None
            cfg = summary.get("config") if isinstance(summary, dict) else None
            if not isinstance(cfg, dict) or not summary.get("complete"):
                raise TuneError(f"{out / 'tune.json'}: not a finished fatcosim tune")
            try:
                values = read_overlay(out / "best.toml")
            except (OSError, ValueError) as exc:
                raise TuneError(f"{out / 'best.toml'}: {exc}") from None
            if hold is None:
                hold = cfg.get("hold") or None  # a tune without hold is verified over the default horizon
            perturb = list(cfg.get("perturb") or ()) if perturb is None else list(perturb)
            files = list(cfg.get("files") or ())
            base_sets = list(cfg.get("sets") or ()) + ([f"plant.fmu={cfg['fmu']}"] if cfg.get("fmu") else [])
            scen = _load(files, base_sets)
            bad = [s for s in scen if isinstance(s, Exception)]
            if bad or not files:
                raise TuneError(str(bad[0]) if bad else f"{out / 'tune.json'}: no scenario files")
            plan = _plan(scen, [p for text in perturb for p in parse_perturb(text)])
            horizons = [hold_horizon(s.run, hold) for s in scen]
        except (TuneError, SpaceError, SweepError) as exc:
            print(f"error: {exc}", file=stream)
            return EXIT_INPUT
        if not _default_fmu_ready(scen, stream):
            return EXIT_BUILD
        try:
            with Engine(jobs=jobs, scheduler=scheduler, stream=stream) as engine:
                stop.on_stop = engine.interrupt
                members, _ = _evaluate(engine, files, plan, horizons, base_sets, [values], 0, stop=stop)
        except _Halt as exc:
            print(f"{stop.name}: stopped; tune.json unchanged" if stop.signum is not None else f"error: {exc}",
                  file=stream)
            return stop.exit_status or EXIT_FAILED
        except EngineError as exc:
            print(f"error: {exc}", file=stream)
            return EXIT_INPUT
        v = _verify_summary(plan, scen, members[0], horizons, perturb)
        summary["verify"] = v
        try:
            _write_json(out / "tune.json", summary)
        except OSError as exc:
            print(f"error: {out / 'tune.json'}: cannot write the verification: {exc.strerror or exc}", file=stream)
            return EXIT_FAILED
        _print_verify(v, stream)
        return EXIT_OK if all(r["status"] == "complete" for r in v["rows"]) else EXIT_FAILED
