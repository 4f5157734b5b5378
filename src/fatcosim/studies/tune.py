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
import os
import hashlib
import json
import sys
import time
from pathlib import Path
from typing import Sequence, TextIO

import numpy as np

from .space import SpaceError, parse_range
from .sweep import EXIT_BUILD, EXIT_FAILED, EXIT_INPUT, EXIT_OK, SweepError

__all__ = ["PENALTY", "OBJECTIVES", "TuneError", "score", "run_tune", "CHECKPOINT"]

#: The score of a candidate whose members all failed at t = 0 is 2 x this [N].
PENALTY = 1000.0
OBJECTIVES = ("worst_max_abs_ef", "mean_rms_ef")
CHECKPOINT = "checkpoint.json"
_OLD_CHECKPOINT = "checkpoint.pkl"  # fatcosim before checkpoint version 2: never loaded
_VERSION = 2
_KEPT = ("status", "reason", "max_abs_ef", "rms_ef", "max_abs_ef_contact", "max_abs_ey", "t_fail",
         "steps", "planned_steps", "t_max_abs_ef")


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
    vals = [m[metric] for m in members]
    out = max(vals) if objective == "worst_max_abs_ef" else sum(vals) / len(vals)
    if ey_weight:
        out += ey_weight * 1e3 * max((m.get("max_abs_ey") or 0.0) for m in members)
    return float(out)


# --------------------------------------------------------------------------- files


def _atomic_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    tmp.replace(path)


def _write_history(path: Path, keys: list[str], names: list[str], history: list[dict]) -> None:
    header = ["evaluation", "batch", *keys, "objective", "status", *(f"{n}:max_abs_ef" for n in names),
              *(f"{n}:rms_ef" for n in names), *(f"{n}:status" for n in names)]
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for h in history:
            mem = h["members"]

            def cell(v):
                return "" if v is None else (repr(v) if isinstance(v, float) else v)
            w.writerow([h["evaluation"], h["batch"], *(repr(h["values"][k]) for k in keys), repr(h["objective"]),
                        h["status"], *(cell(mem[n].get("max_abs_ef")) for n in names),
                        *(cell(mem[n].get("rms_ef")) for n in names), *(mem[n].get("status") for n in names)])
    tmp.replace(path)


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
             "fmu": (str, type(None))}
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


def _evaluate(engine, files, names, base_sets, candidates, first_index, keep_samples=False, stop=None):
    """Every candidate (dict key -> value) at every scenario; returns (members per candidate, columns).

    Raises `_Halt` when ``stop`` (the command's StopSignals) was triggered or the engine lost runs:
    that batch is not told to CMA-ES (the checkpoint of the last whole batch stays)."""
    from ..engine.tasks import RunSpec
    from ..scenario.overlay import format_set

    specs, members, columns = [], [], {}
    for j, values in enumerate(candidates):
        sets = list(base_sets) + [format_set(k, v) for k, v in values.items()]
        mem = {}
        for name, s in zip(names, _load(files, sets)):
            if isinstance(s, Exception):  # a value the loader refuses: the member failed
                mem[name] = {"status": "failed", "reason": str(s), "steps": 0, "planned_steps": 0}
            else:
                mem[s.name] = None
                specs.append(RunSpec(s, f"{first_index + j}/{s.name}", keep_samples))
        members.append(mem)
    for o in engine.run_many(specs, stop=stop):
        if o.status == "lost":
            raise _Halt(engine.lost or "the engine lost runs")
        idx, name = o.label.split("/", 1)
        m = {k: o.metrics.get(k) for k in _KEPT}
        m["status"] = o.status
        members[int(idx) - first_index][name] = m
        if keep_samples and o.columns is not None:
            columns[(int(idx) - first_index, name)] = o.columns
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


def _config(files, params, objective, ey_weight, budget, seed, popsize, sigma0, sets, fmu) -> dict:
    return {"files": [str(f) for f in files], "params": [r.text() for r in params], "objective": objective,
            "ey_weight": float(ey_weight), "budget": int(budget), "seed": int(seed),
            "popsize": popsize, "sigma0": float(sigma0), "sets": list(sets), "fmu": str(fmu) if fmu else None}


def run_tune(files: Sequence[str | Path] = (), out: str | Path = "tune", **options) -> int:
    """Tune, or carry on a tune (``resume=DIR``); ``options`` are the keywords of `_tune` (``params``,
    ``objective``, ``budget``, ``seed``, ...); see the module docstring.

    SIGINT and SIGTERM are recorded from the start, never fatal
    (`fatcosim.engine.interrupt.StopSignals`): the runs in progress are interrupted, the batch
    they belong to is not counted (the checkpoint of the last whole batch stays, for
    ``--resume``), and the exit status is 130 / 143.
    """
    from ..engine.interrupt import StopSignals

    with StopSignals() as stop:
        status = _tune(files, out, stop=stop, **options)
    return stop.exit_status or status


def _tune(files: Sequence[str | Path] = (), out: str | Path = "tune", *, params: Sequence[str] = (),
          objective: str = "worst_max_abs_ef", ey_weight: float = 0.0, budget: int = 400, seed: int = 0,
          popsize: int | None = None, sigma0: float = 0.25, sets: Sequence[str] = (),
          jobs: int | None = None, scheduler: str | None = None, resume: str | Path | None = None,
          fmu: str | Path | None = None, command: str = "", stream: TextIO | None = None,
          stop=None) -> int:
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
            cfg = _config(files, ranges, objective, ey_weight, budget, seed, popsize, sigma0, sets, fmu)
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
    if any(s.plant.fmu is None for s in scen):
        from ..plant.build import ensure_fmu_or_report
        if ensure_fmu_or_report(stream) is None:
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
        _write_history(out / "history.csv", keys, names, st["history"])

    engine_info: dict = {}
    try:
        with Engine(jobs=jobs, scheduler=scheduler, stream=stream) as engine:
            stop.on_stop = engine.interrupt
            engine_info = dict(engine.info)
            if state is None:
                n_gen = max(1, cfg["budget"] // es.popsize)
                print(f"fatcosim tune: {len(keys)} key(s), {len(files)} scenario(s), CMA-ES population "
                      f"{es.popsize} x {n_gen} generation(s) = {es.popsize * n_gen} evaluation(s) "
                      f"({es.popsize * n_gen * len(files)} runs) -> {out}/", file=stream, flush=True)
                # evaluation 0, the "before": every file as given (its own values of the keys)
                members, _ = _evaluate(engine, files, names, base_sets, [{}], 0, stop=stop)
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
                members, _ = _evaluate(engine, files, names, base_sets, cands, first, stop=stop)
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
            members, cols = _evaluate(engine, files, names, base_sets, [{}, best["values"]], 0, keep_samples=True,
                                      stop=stop)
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
        return _finish(out, state, ranges, keys, names, scen, members, cols, best, engine_info, t_start, stream)
    except OSError as exc:
        print(write_failure(str(out), exc, f"no tune.json written; resume with: fatcosim tune --resume {out}"),
              file=stream)
        return EXIT_FAILED


def _finish(out, state, ranges, keys, names, scen, members, cols, best, engine_info, t_start, stream) -> int:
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
        "scenarios": {n: {"before": members[0][n], "after": members[1][n]} for n in names},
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
    return EXIT_OK if all(m["status"] == "complete" for m in members[1].values()) else EXIT_FAILED
