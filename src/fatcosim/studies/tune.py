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

import datetime as _dt
import math
import json
import time
from pathlib import Path
from typing import Sequence, TextIO

import numpy as np

from .checkpoint import (CHECKPOINT, _KEPT, _VERSION, _read_checkpoint, _replay, _sha256_data,  # noqa: F401
                         _sha256_file, _verify_inputs, _write_checkpoint, _write_history)
from .driver import BuildFailed, Outcome, Study, StudyInputError, WriteFailed
from .members import HOLD_WINDOWS, Perturbation, hold_horizon, hold_metrics, parse_perturb  # noqa: F401
from .members import _horizon_line
from .objective import OBJECTIVES, PENALTY, TuneError, _worst, score  # noqa: F401
from .tune_figures import before_after_figure, convergence_figure  # noqa: F401
from .space import SpaceError, parse_range
from .sweep import SweepError

__all__ = ["PENALTY", "OBJECTIVES", "TuneError", "Perturbation", "parse_perturb", "hold_horizon", "hold_metrics",
           "score", "run_tune", "run_verify", "CHECKPOINT"]


class _Halt(Exception):
    """A batch that cannot count: the command was stopped (SIGINT/SIGTERM) or the engine lost runs."""


def _default_fmu_ready(scen, stream) -> bool:
    """The default plant FMU is built if a scenario runs on it; False after the one-line build
    error on ``stream`` (the command then exits 3)."""
    if any(s.plant.fmu is None for s in scen):
        from ..plant.build import ensure_fmu_or_report
        return ensure_fmu_or_report(stream) is not None
    return True


# --------------------------------------------------------------------------- evaluation


class _Sources:
    """The tune's scenario files, each read and parsed once (issue 24: re-parsing the TOML cost
    some 11.6 ms a candidate); `load` builds a scenario from the parsed data and ``--set``'s as
    ``load_scenario(files[i], sets)`` does (the same resolved path, checks and errors)."""

    def __init__(self, files) -> None:
        self.files = list(files)
        self._raw: dict[int, object] = {}
        self.reads = 0  # how many files were read and parsed (tests: each at most once)

    def __len__(self) -> int:
        return len(self.files)

    def load(self, i: int, sets):
        """``load_scenario(files[i], sets)``, from the file's data parsed once."""
        from ..data import resolve_scenario_path
        from ..scenario.reading import read_toml
        from ..scenario.schema import ScenarioError, scenario_from_dict
        if i not in self._raw:
            self.reads += 1
            try:
                path = resolve_scenario_path(self.files[i])
                self._raw[i] = (path, read_toml(path))
            except ScenarioError as exc:  # kept: every load of the file fails with it, as before
                self._raw[i] = exc
        raw = self._raw[i]
        if isinstance(raw, ScenarioError):
            raise raw
        path, data = raw
        return scenario_from_dict(data, path, sets)


def _load(files, sets):
    """Every file (a list of paths or `_Sources`) with ``sets``: a Scenario, or the ScenarioError
    that refused it."""
    from ..scenario.schema import ScenarioError
    src = files if isinstance(files, _Sources) else _Sources(files)
    out = []
    for i in range(len(src)):
        try:
            out.append(src.load(i, sets))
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
    from ..scenario.schema import ScenarioError

    src = files if isinstance(files, _Sources) else _Sources(files)  # each file parsed once
    specs, members, columns, windows = [], [], {}, {}
    for j, values in enumerate(candidates):
        sets = list(base_sets) + [format_set(k, v) for k, v in values.items()]
        loaded = _load(src, sets)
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
                run = src.load(i, sets + extra) if extra else s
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


def _record(history, index, batch, values, members, objective, ey_weight, point=None):
    h = {"evaluation": index, "batch": batch, "values": dict(values), "members": members,
         "objective": score(list(members.values()), objective, ey_weight), "status": _worst(members),
         "point": None if point is None else [float(u) for u in point]}
    history.append(h)
    return h


# --------------------------------------------------------------------------- driver


def _config(files, params, objective, ey_weight, budget, seed, popsize, sigma0, sets, fmu, hold, perturb) -> dict:
    return {"files": [str(f) for f in files], "params": [r.text() for r in params], "objective": objective,
            "ey_weight": float(ey_weight), "budget": int(budget), "seed": int(seed),
            "popsize": popsize, "sigma0": float(sigma0), "sets": list(sets), "fmu": str(fmu) if fmu else None,
            "hold": None if hold is None else float(hold), "perturb": list(perturb)}


def run_tune(files: Sequence[str | Path] = (), out: str | Path = "tune", *, params: Sequence[str] = (),
             objective: str = "worst_max_abs_ef", ey_weight: float = 0.0, budget: int = 400, seed: int = 0,
             popsize: int | None = None, sigma0: float = 0.25, sets: Sequence[str] = (),
             jobs: int | None = None, scheduler: str | None = None, resume: str | Path | None = None,
             fmu: str | Path | None = None, command: str = "", stream: TextIO | None = None,
             hold: float | None = None, perturb: Sequence[str] | None = None) -> Outcome:
    """Tune, or carry on a tune (``resume=DIR``), on the study driver (`fatcosim.studies.driver.drive`);
    see the module docstring.

    SIGINT and SIGTERM are recorded from the start, never fatal
    (`fatcosim.engine.interrupt.StopSignals`): the runs in progress are interrupted, the batch
    they belong to is not counted (the checkpoint of the last whole batch stays, for
    ``--resume``), and the outcome carries the signal. Each generation is one batch of runs
    (`fatcosim.engine.tasks.Engine.run_many`) on the same engine, whose plant children stay warm.

    Returns
    -------
    Outcome
        ``failed`` the best point's members that did not complete (0: done); ``complete``
        False when stopped by SIGINT / SIGTERM (``signum``) or when the engine lost runs (one
        line on ``stream``): the checkpoint of the last finished batch is kept. A tune already
        complete: ``Outcome(folder=None)``. Raises `StudyInputError` (bad input),
        `BuildFailed` (the FMU build failed) or `WriteFailed`.
    """
    from .driver import drive
    study = _TuneStudy(files, out, dict(params=params, objective=objective, ey_weight=ey_weight, budget=budget,
                                        seed=seed, popsize=popsize, sigma0=sigma0, sets=sets, resume=resume,
                                        fmu=fmu, command=command, hold=hold, perturb=perturb))
    # a resumed tune writes into its --resume folder
    return drive(study, resume or out, jobs=jobs, scheduler=scheduler, stream=stream)


class _TuneStudy(Study):
    """A tune as the driver runs it: the checks (and a resume's checkpoint replayed into a fresh
    CMA-ES), the folder's files claimed, evaluation 0 and one batch per generation on the one
    engine (checkpointed after each), the final runs, then `_finish` (``tune.json`` last)."""

    kind, what = "tune", "the tune"

    def __init__(self, files, out, options: dict) -> None:
        self.files, self.out, self.o = files, out, options

    def check(self, stream) -> list | None:
        from ..imports import import_cma
        cma = import_cma()  # without scipy and pyplot (issue 24: 2-4 s of the tune)
        from ..scenario.overlay import get_value

        files, out, o = self.files, self.out, self.o
        params, objective, ey_weight, budget, seed = o["params"], o["objective"], o["ey_weight"], o["budget"], o["seed"]
        popsize, sigma0, sets, resume, fmu = o["popsize"], o["sigma0"], o["sets"], o["resume"], o["fmu"]
        hold, perturb = o["hold"], o["perturb"]
        self.t_start, self.stream = time.perf_counter(), stream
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
                    return None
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
            raise StudyInputError(str(exc)) from None
        if not _default_fmu_ready(scen, stream):
            raise BuildFailed()
        out = Path(out)
        self.not_written = f"no tune.json written; resume with: fatcosim tune --resume {out}"
        self.resume = state is not None
        self.__dict__.update(out=out, state=state, cfg=cfg, files=files, ranges=ranges, keys=keys,
                             base_sets=base_sets, scen=scen, names=names, plan=plan, member_names=member_names,
                             horizons=horizons, x0_values=x0_values, es=es)
        return []

    def claim(self, owned) -> None:
        out, state, names = self.out, self.state, self.names
        owned.claim(*(n + t for n in (CHECKPOINT, "history.csv", "best.toml", "tune.json") for t in ("", ".tmp")),
                    "convergence.png", *(f"{n}_force.png" for n in names))
        if state is not None:
            (out / "tune.json").unlink(missing_ok=True)

    def _save_checkpoint(self, st) -> None:
        _write_checkpoint(self.out / CHECKPOINT, st)
        _write_history(self.out / "history.csv", self.keys, self.member_names, st["history"],
                       any(h is not None for h in self.horizons))

    def run(self, engine, done) -> Outcome | None:
        stop, stream, out, es, state, cfg = done.stop, self.stream, self.out, self.es, self.state, self.cfg
        files, plan, horizons, base_sets, ranges, keys = (self.files, self.plan, self.horizons, self.base_sets,
                                                          self.ranges, self.keys)
        scen, x0_values, t_start, save_checkpoint = self.scen, self.x0_values, self.t_start, self._save_checkpoint
        obj, w, command = cfg["objective"], cfg["ey_weight"], self.o["command"]
        self.engine_info = dict(done.engine_info)
        src = _Sources(files)  # each scenario file read and parsed once for the whole tune
        try:
            if state is None:
                n_gen = max(1, cfg["budget"] // es.popsize)
                print(f"fatcosim tune: {len(keys)} key(s), {len(files)} scenario(s) x {len(plan) // len(files)} "
                      f"condition(s) ({len(plan)} members), CMA-ES population "
                      f"{es.popsize} x {n_gen} generation(s) = {es.popsize * n_gen} evaluation(s) "
                      f"({es.popsize * n_gen * len(plan)} runs) -> {out}/", file=stream, flush=True)
                print("  " + _horizon_line(scen, horizons), file=stream, flush=True)
                # evaluation 0, the "before": every file as given (its own values of the keys)
                members, _ = _evaluate(engine, src, plan, horizons, base_sets, [{}], 0, stop=stop)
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
                members, _ = _evaluate(engine, src, plan, horizons, base_sets, cands, first, stop=stop)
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
            members, cols = _evaluate(engine, src, plan, horizons, base_sets, [{}, best["values"]], 0, keep_samples=True,
                                      stop=stop)
            if any(h is not None for h in horizons):
                verify = (members[1], horizons)  # the final "after" runs are the verification
            else:  # a tune without hold: the verification runs over the default horizon
                vh = [hold_horizon(s.run, None) for s in scen]
                vm, _ = _evaluate(engine, src, plan, vh, base_sets, [best["values"]], 0, stop=stop)
                verify = (vm[0], vh)
        except _Halt as exc:
            head = f"{stop.name}: stopped" if stop.signum is not None else f"error: {exc}"
            print(f"{head}; the checkpoint of the last finished batch is in {out / CHECKPOINT}; carry on with: "
                  f"fatcosim tune --resume {out}" if (out / CHECKPOINT).is_file() else f"{head}; nothing to resume",
                  file=stream)
            return Outcome(out, complete=False)
        self.state, self.members, self.cols, self.best, self.verify = state, members, cols, best, verify
        return None

    def finish(self, done, stream) -> Outcome:
        return _finish(self.out, self.state, self.ranges, self.keys, self.names, self.scen, self.members, self.cols,
                       self.best, self.engine_info, self.t_start, stream, self.plan, self.horizons, self.verify)


def _finish(out, state, ranges, keys, names, scen, members, cols, best, engine_info, t_start, stream,
            plan, horizons, verify) -> Outcome:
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
    after = list(members[1].values())
    return Outcome(out, len(after), len(after), sum(m["status"] != "complete" for m in after))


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
               jobs: int | None = None, scheduler: str | None = None, stream: TextIO | None = None) -> Outcome:
    """``fatcosim tune --verify DIR``: rerun ``DIR/best.toml`` over the hold horizon and the
    perturbations, on the study driver (`fatcosim.studies.driver.drive`; the tune's folder is
    taken as it is, only ``tune.json`` is rewritten).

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
    Outcome
        ``failed`` the members that did not complete (the table, in ``tune.json``'s ``verify``
        and on ``stream``, says whether the set holds); ``complete`` False and ``signum`` when
        stopped (tune.json unchanged). Raises `StudyInputError` (bad input), `BuildFailed`,
        `WriteFailed` (tune.json could not be written).
    """
    from .driver import drive
    return drive(_VerifyStudy(Path(out), hold, perturb), out, jobs=jobs, scheduler=scheduler, stream=stream)


class _VerifyStudy(Study):
    """``tune --verify`` as the driver runs it: the finished tune's files checked, one batch of
    the best set's members, the verification table into ``tune.json``."""

    kind, what, unowned = "tune", "the verification", True

    def __init__(self, out: Path, hold, perturb) -> None:
        self.out, self.hold, self.perturb = out, hold, perturb

    def check(self, stream) -> list:
        from ..scenario.overlay import read_overlay

        out, hold, perturb = self.out, self.hold, self.perturb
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
            raise StudyInputError(str(exc)) from None
        if not _default_fmu_ready(scen, stream):
            raise BuildFailed()
        self.__dict__.update(summary=summary, values=values, perturb=perturb, files=files, base_sets=base_sets,
                             scen=scen, plan=plan, horizons=horizons)
        return []

    def run(self, engine, done) -> Outcome | None:
        stop = done.stop
        try:
            self.members, _ = _evaluate(engine, self.files, self.plan, self.horizons, self.base_sets, [self.values], 0,
                                        stop=stop)
        except _Halt as exc:
            print(f"{stop.name}: stopped; tune.json unchanged" if stop.signum is not None else f"error: {exc}",
                  file=self._stream)
            return Outcome(self.out, complete=False)
        return None

    def begin(self, owned, stream) -> None:
        self._stream = stream

    def finish(self, done, stream) -> Outcome:
        from .sweep import _write_json
        out = self.out
        v = _verify_summary(self.plan, self.scen, self.members[0], self.horizons, self.perturb)
        self.summary["verify"] = v
        try:
            _write_json(out / "tune.json", self.summary)
        except OSError as exc:
            raise WriteFailed(f"error: {out / 'tune.json'}: cannot write the verification: "
                              f"{exc.strerror or exc}") from None
        _print_verify(v, stream)
        return Outcome(out, len(v["rows"]), len(v["rows"]), sum(r["status"] != "complete" for r in v["rows"]))
