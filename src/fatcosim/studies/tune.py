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

Files in ``DIR``: ``checkpoint.pkl`` and ``history.csv`` after every batch
(atomically replaced); when the budget is spent ``best.toml``, ``convergence.png``,
``<scenario>_force.png`` (before/after) and, last, ``tune.json``. ``--resume DIR``
carries on from the checkpoint: the optimiser's state and numpy's random state
are restored, so an interrupted and resumed tune ends exactly where an
uninterrupted one does.
"""

from __future__ import annotations

import csv
import datetime as _dt
import math
import os
import pickle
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
CHECKPOINT = "checkpoint.pkl"
_VERSION = 1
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


def _record(history, index, batch, values, members, objective, ey_weight):
    worst = "complete"
    for m in members.values():
        if m["status"] != "complete":
            worst = m["status"]
            break
    h = {"evaluation": index, "batch": batch, "values": dict(values), "members": members,
         "objective": score(list(members.values()), objective, ey_weight), "status": worst}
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
    import cma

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
            try:
                state = pickle.loads((out / CHECKPOINT).read_bytes())
            except FileNotFoundError:
                raise TuneError(f"{out}: no {CHECKPOINT} to resume from") from None
            except Exception as exc:
                raise TuneError(f"{out / CHECKPOINT}: unreadable checkpoint: {type(exc).__name__}: {exc}") from None
            if state.get("version") != _VERSION:
                raise TuneError(f"{out / CHECKPOINT}: checkpoint version {state.get('version')}, expected {_VERSION}")
            cfg = state["config"]
            if state.get("done"):
                print(f"{out}: this tune is already complete (tune.json); nothing to resume", file=stream)
                return EXIT_OK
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
    except (TuneError, SpaceError, SweepError) as exc:
        print(f"error: {exc}", file=stream)
        return EXIT_INPUT
    if any(s.plant.fmu is None for s in scen):
        from ..plant.build import ensure_fmu_or_report
        if ensure_fmu_or_report(stream) is None:
            return EXIT_BUILD
    out = Path(out)
    obj, w = cfg["objective"], cfg["ey_weight"]
    try:
        out.mkdir(parents=True, exist_ok=True)
        if state is None:  # a fresh tune replaces a previous one's files whole
            for p in ("tune.json", "best.toml", "convergence.png", "history.csv", CHECKPOINT):
                (out / p).unlink(missing_ok=True)
            for p in out.glob("*_force.png"):
                p.unlink()
        else:
            (out / "tune.json").unlink(missing_ok=True)
    except OSError as exc:
        print(f"error: {out}: cannot write the tune here: {exc.strerror or exc}", file=stream)
        return EXIT_INPUT

    def save_checkpoint(st):
        _atomic_bytes(out / CHECKPOINT, pickle.dumps(st, protocol=pickle.HIGHEST_PROTOCOL))
        _write_history(out / "history.csv", keys, names, st["history"])

    engine_info: dict = {}
    try:
        with Engine(jobs=jobs, scheduler=scheduler) as engine:
            stop.on_stop = engine.interrupt
            engine_info = dict(engine.info)
            if state is None:
                np.random.seed(cfg["seed"] + 1)
                x0 = [min(0.999, max(0.001, r.unit(x0_values[r.key]))) for r in ranges]
                opts = {"bounds": [0.0, 1.0], "seed": cfg["seed"] + 1, "verbose": -9, "verb_log": 0,
                        "verb_disp": 0, "verb_filenameprefix": str(out / "cma_"), "maxfevals": 10 ** 9}
                if cfg["popsize"]:
                    opts["popsize"] = cfg["popsize"]
                es = cma.CMAEvolutionStrategy(x0, cfg["sigma0"], opts)
                n_gen = max(1, cfg["budget"] // es.popsize)
                print(f"fatcosim tune: {len(keys)} key(s), {len(files)} scenario(s), CMA-ES population "
                      f"{es.popsize} x {n_gen} generation(s) = {es.popsize * n_gen} evaluation(s) "
                      f"({es.popsize * n_gen * len(files)} runs) -> {out}/", file=stream, flush=True)
                # evaluation 0, the "before": every file as given (its own values of the keys)
                members, _ = _evaluate(engine, files, names, base_sets, [{}], 0, stop=stop)
                history: list[dict] = []
                h = _record(history, 0, 0, x0_values, members[0], obj, w)
                print(f"[before] {obj} = {h['objective']:.4g} N ({h['status']})", file=stream, flush=True)
                state = {"version": _VERSION, "config": cfg, "es": es, "generation": 0, "n_gen": n_gen,
                         "history": history, "rng": np.random.get_state(), "done": False,
                         "started": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
                         "command": command, "stop": None}
                save_checkpoint(state)
            else:
                es = state["es"]
                np.random.set_state(state["rng"])
                print(f"fatcosim tune: resuming {out}/ at generation {state['generation'] + 1} of "
                      f"{state['n_gen']} ({len(state['history'])} evaluation(s) done)", file=stream, flush=True)
            history = state["history"]
            while state["generation"] < state["n_gen"] and not es.stop():
                g = state["generation"] + 1
                X = es.ask()
                cands = [{r.key: r.value(u) for r, u in zip(ranges, x)} for x in X]
                first = len(history)
                members, _ = _evaluate(engine, files, names, base_sets, cands, first, stop=stop)
                vals = [_record(history, first + j, g, c, m, obj, w)["objective"]
                        for j, (c, m) in enumerate(zip(cands, members))]
                es.tell(X, vals)
                state.update(generation=g, rng=np.random.get_state())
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
    return _finish(out, state, ranges, keys, names, scen, members, cols, best, engine_info, t_start, stream)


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
        "popsize": state["es"].popsize, "penalised": sum(1 for h in history if h["objective"] >= PENALTY),
        "stopped_early": state.get("stop"), "config": cfg, "command": state.get("command"),
        "started": state.get("started"), "engine": engine_info, "figures": figures,
        "wall_s_last_session": time.perf_counter() - t_start,
    }
    state["done"] = True
    _atomic_bytes(out / CHECKPOINT, pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL))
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
