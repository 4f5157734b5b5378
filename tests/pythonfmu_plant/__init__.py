"""PythonFMU plants for the plant-swap tests: the finger under another tool's names
(`finger_plant_py.py`), a stub that meets almost none of the contract (`stub_plant_py.py`) and an
impostor with every contract name and the physics of a first-order lag (`impostor_plant_py.py`)."""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).resolve().parent
FINGER_SCRIPT = HERE / "finger_plant_py.py"
STUB_SCRIPT = HERE / "stub_plant_py.py"
IMPOSTOR_SCRIPT = HERE / "impostor_plant_py.py"


def build(script: Path, dest: Path) -> Path:
    """Build the PythonFMU ``script`` into the folder ``dest`` (offline: pythonfmu ships its
    binary) and return the FMU's path."""
    from pythonfmu import FmuBuilder

    dest.mkdir(parents=True, exist_ok=True)
    return Path(FmuBuilder.build_FMU(script, dest=dest))
