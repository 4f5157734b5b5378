"""A tune's files written as it goes: ``history.csv`` and ``checkpoint.json`` (plain JSON data with
its SHA-256, never code), read back and verified for ``--resume`` by replaying it into a fresh
CMA-ES (`fatcosim.studies.tune`'s module docstring says what is checked)."""

from __future__ import annotations

import csv
import hashlib
import json
from pathlib import Path

from ..atomic import replacing, write_atomic
from .objective import OBJECTIVES, TuneError, _worst, score

CHECKPOINT = "checkpoint.json"
_OLD_CHECKPOINT = "checkpoint.pkl"  # fatcosim before checkpoint version 2: never loaded
_VERSION = 3  # 3: the settings record hold and perturb
_KEPT = ("status", "reason", "max_abs_ef", "rms_ef", "max_abs_ef_contact", "max_abs_ey", "t_fail",
         "steps", "planned_steps", "t_max_abs_ef")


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
