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

__all__ = ["checkout_root", "plant_src_dir", "scenarios_dir", "docs_dir", "fmu_dir", "resolve_scenario_path"]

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
    """The shipped scenarios (``paper/``, ``paper-gains/``, ``examples/``)."""
    root = checkout_root()
    return root / "scenarios" if root is not None else _HERE / "scenarios"


def docs_dir() -> Path:
    """The documentation: ``<checkout>/docs``, or the packaged copy, which holds only the pages
    the FMU and the shipped scenarios cite (``docs/plant.md``, ``docs/equations.md``)."""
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


def resolve_scenario_path(path: str | os.PathLike) -> Path:
    """``path`` itself when it exists; else, for a relative ``scenarios/...`` path (as the
    README and the docs write them), the shipped copy, so that ``fatcosim run
    scenarios/paper/4.1_ke40k.toml`` works from any directory after a plain install.
    Otherwise ``path`` unchanged (the caller reports it missing)."""
    p = Path(path)
    if p.exists() or p.is_absolute():
        return p
    parts = p.parts
    if len(parts) > 1 and parts[0] == "scenarios":
        shipped = scenarios_dir().joinpath(*parts[1:])
        if shipped.exists():
            return shipped
    return p
