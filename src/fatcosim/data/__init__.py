"""Where fatcosim's own files are: the plant sources, the shipped scenarios, the docs, the built FMUs.

In a source checkout (an editable install, or ``src/`` on the path) these are the
repository's ``plant_src/``, ``scenarios/``, ``docs/`` and ``fmus/``. An installed wheel carries
``plant_src/``, ``scenarios/`` and the docs that the FMU and the shipped files cite
(``docs/plant.md``, ``docs/equations.md``) as package data (``fatcosim/data/plant_src``,
``fatcosim/data/scenarios``, ``fatcosim/data/docs``; pyproject.toml maps the repository's
top-level folders there),
and the FMUs are built into a user cache: ``$FATCOSIM_FMU_DIR`` if set, else
``$XDG_CACHE_HOME/fatcosim/<version>/fmus`` (``~/.cache/...`` without XDG_CACHE_HOME).
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["checkout_root", "plant_src_dir", "scenarios_dir", "fmu_dir", "docs_dir", "resolve_scenario_path", "SET_ORDER"]

_HERE = Path(__file__).resolve().parent  # src/fatcosim/data or site-packages/fatcosim/data


def checkout_root() -> Path | None:
    """The repository root when fatcosim runs from a source checkout (``<root>/src/fatcosim``
    beside ``<root>/plant_src``), else None."""
    root = _HERE.parents[2]
    if _HERE.parents[1].name == "src" and (root / "plant_src" / "FingerPlant" / "model.c").is_file():
        return root
    return None


def plant_src_dir() -> Path:
    """The C plant's sources: ``<checkout>/plant_src`` or the packaged copy."""
    root = checkout_root()
    return root / "plant_src" if root is not None else _HERE / "plant_src"


def scenarios_dir() -> Path:
    """The shipped scenarios (``paper/``, ``paper-gains/``, ``examples/``, ...; :data:`SET_ORDER`)."""
    root = checkout_root()
    return root / "scenarios" if root is not None else _HERE / "scenarios"


def docs_dir() -> Path:
    """The project's documentation (``docs/*.md``, which commands, reports and the FMU cite):
    ``<checkout>/docs`` or the packaged copy."""
    root = checkout_root()
    return root / "docs" if root is not None else _HERE / "docs"


def fmu_dir() -> Path:
    """Where the default plant FMUs are built: ``<checkout>/fmus``, else the user cache."""
    if os.environ.get("FATCOSIM_FMU_DIR"):
        return Path(os.environ["FATCOSIM_FMU_DIR"]).expanduser()
    root = checkout_root()
    if root is not None:
        return root / "fmus"
    from .. import __version__

    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache").expanduser()
    return cache / "fatcosim" / __version__ / "fmus"


#: The order in which a bare scenario name is looked up in the shipped sets (the first set that
#: has it wins; `fatcosim scenarios list` shows each file as ``set/name``, which is never ambiguous).
SET_ORDER = ("paper", "examples", "tuned", "baselines", "paper-gains", "paper-gains-TF1")


def resolve_scenario_path(path: str | os.PathLike) -> Path:
    """Where the scenario (file or folder) ``path`` is, for every command and the Python API.

    In this order: ``path`` itself when it exists (or is absolute); a relative ``scenarios/...``
    path (as the README and the docs write them) in the shipped scenarios; a path relative to the
    shipped scenarios (``paper/4.1_ke40k.toml``, ``paper``), with or without ``.toml``; a bare
    name (``4.1_ke40k``) in the shipped sets in :data:`SET_ORDER`. So ``fatcosim run
    4.1_ke40k`` works from any directory after a plain install. Otherwise ``path`` unchanged
    (the caller reports it missing, naming it)."""
    p = Path(path)
    if p.exists() or p.is_absolute():
        return p
    parts = p.parts
    if not parts:
        return p
    shipped = scenarios_dir()
    rel = Path(*parts[1:]) if len(parts) > 1 and parts[0] == "scenarios" else p
    for candidate in (shipped / rel, shipped / rel.with_name(rel.name + ".toml")):
        if rel.name and candidate.exists():
            return candidate
    if len(parts) == 1:
        stem = p.name[:-5] if p.name.endswith(".toml") else p.name
        for name in SET_ORDER:
            candidate = shipped / name / f"{stem}.toml"
            if candidate.is_file():
                return candidate
    return p
