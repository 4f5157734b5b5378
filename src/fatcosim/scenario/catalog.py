"""The shipped scenarios as a catalogue: list them, copy one to edit (`fatcosim scenarios`).

A *set* is a folder of scenario files under the shipped ``scenarios/`` (``paper``,
``paper-gains``, ``tuned/robust_all``, ...); the ``params/`` folders hold parameter overlays, not
scenarios, and are not sets. Each entry is named ``set/name``, which `fatcosim.data.
resolve_scenario_path` takes as it is (a bare ``name`` takes the first set of
`fatcosim.data.SET_ORDER` that has it). Reading the catalogue parses each file's top-level
``name``, ``description`` and ``expected_max_abs_ef`` with tomllib; nothing is validated or run.
"""

from __future__ import annotations

import re
import shutil
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..data import SET_ORDER, scenarios_dir

__all__ = ["Entry", "CatalogError", "entries", "sets", "copy_scenario"]


class CatalogError(ValueError):
    """A catalogue request that cannot be served (one line; exit status 2)."""


@dataclass(frozen=True)
class Entry:
    """One shipped scenario file: its set, its file name's stem, the file, and what it says of
    itself (``description``; ``expected`` = ``expected_max_abs_ef`` [N], None where it has none)."""

    set: str
    name: str
    path: Path
    description: str
    expected: float | None

    @property
    def ref(self) -> str:
        """``set/name``: what to give to `run`, `report`, `sweep`, `tune`, or `copy`."""
        return f"{self.set}/{self.name}"


def _set_key(name: str):
    top = name.split("/")[0]
    return (SET_ORDER.index(top) if top in SET_ORDER else len(SET_ORDER), name)


def _natural(stem: str):
    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", stem)]


def sets(root: Path | None = None) -> list[str]:
    """The set names (folders holding ``*.toml`` scenario files), in :data:`SET_ORDER` first."""
    root = root or scenarios_dir()
    found = {str(p.parent.relative_to(root)) for p in root.rglob("*.toml")
             if "params" not in p.relative_to(root).parts}
    return sorted(found, key=_set_key)


def entries(only: str | None = None, root: Path | None = None) -> list[Entry]:
    """The shipped scenario files, of the set ``only`` (and its sub-sets) or of all sets.

    Raises
    ------
    CatalogError
        ``only`` is not a set (the message lists the sets).
    """
    root = root or scenarios_dir()
    names = sets(root)
    chosen = [n for n in names if only is None or n == only or n.startswith(only + "/")]
    if only is not None and not chosen:
        raise CatalogError(f"--set {only}: no such scenario set (sets: {', '.join(names)})")
    out = []
    for name in chosen:
        for path in sorted((root / name).glob("*.toml"), key=lambda p: _natural(p.stem)):
            try:
                data = tomllib.loads(path.read_text())
            except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
                raise CatalogError(f"{path}: cannot be read: {exc}") from None
            expected = data.get("expected_max_abs_ef")
            out.append(Entry(name, path.stem, path, str(data.get("description", "")),
                             float(expected) if isinstance(expected, (int, float)) else None))
    return out


def _referenced_files(data) -> list[str]:
    """Every ``table_file`` value anywhere in a parsed scenario (relative to its folder)."""
    found = []
    if isinstance(data, dict):
        for key, value in data.items():
            if key == "table_file" and isinstance(value, str):
                found.append(value)
            else:
                found += _referenced_files(value)
    elif isinstance(data, list):
        for item in data:
            found += _referenced_files(item)
    return found


_FMU_LINE = re.compile(r'^(\s*fmu\s*=\s*)"([^"]*)"(.*)$')


def copy_scenario(source: Path, dest_dir: Path) -> list[Path]:
    """Copy the scenario file ``source`` and the table files it names into ``dest_dir`` (made if
    needed), so that the copy runs as it is; a relative ``plant.fmu`` is rewritten to the
    absolute path it stood for. Returns the files written.

    Raises
    ------
    CatalogError
        ``source`` cannot be read, a table file it names is missing, or a file of the copy is
        already in ``dest_dir`` (nothing is overwritten; nothing is written then).
    """
    try:
        text = source.read_text()
        data = tomllib.loads(text)
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise CatalogError(f"{source}: cannot be read: {exc}") from None
    tables = []
    for rel in _referenced_files(data):
        src = (source.parent / rel).resolve()
        if not src.is_file():
            raise CatalogError(f"{source}: table_file {rel!r} is missing ({src})")
        if Path(rel).is_absolute() or ".." in Path(rel).parts:
            continue  # it names a file outside the scenario's folder: left where it is
        tables.append((src, dest_dir / rel))
    fmu = (data.get("plant") or {}).get("fmu")
    if isinstance(fmu, str) and not Path(fmu).is_absolute():
        absolute = str((source.parent / fmu).resolve())
        lines = text.splitlines(keepends=True)
        in_plant = False
        for i, line in enumerate(lines):
            if line.strip().startswith("["):
                in_plant = line.strip() == "[plant]"
            m = _FMU_LINE.match(line.rstrip("\n"))
            if in_plant and m and m.group(2) == fmu:
                lines[i] = f'{m.group(1)}"{absolute}"{m.group(3)}  # was {fmu!r}, relative to the shipped file\n'
        text = "".join(lines)
    targets = [dest_dir / source.name] + [t for _, t in tables]
    in_the_way = [str(t) for t in targets if t.exists() or t.is_symlink()]
    if in_the_way:
        raise CatalogError(f"{in_the_way[0]}: exists; fatcosim overwrites nothing it did not write "
                           "(choose another folder, or remove it yourself)"
                           + (f" ({len(in_the_way) - 1} more in the way)" if len(in_the_way) > 1 else ""))
    try:
        dest_dir.mkdir(parents=True, exist_ok=True)
        written = []
        for src, dst in tables:
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dst)
            written.append(dst)
        (dest_dir / source.name).write_text(text)
        written.insert(0, dest_dir / source.name)
    except OSError as exc:
        raise CatalogError(f"{dest_dir}: cannot write the copy: {exc.strerror or exc}") from None
    return written
