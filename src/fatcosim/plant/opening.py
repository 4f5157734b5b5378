"""Opening a plant FMU: its model description read once and checked before any contract, the FMI
interface chosen (co-simulation, or Model Exchange for an FMU that offers only that), and
:func:`open_plant`, which makes the plant object of that interface (`fatcosim.plant.fmu.FMUPlant`
or `fatcosim.plant.me.MEPlant`).
"""

from __future__ import annotations

import os
import zipfile
from xml.etree import ElementTree
from pathlib import Path

from fmpy import read_model_description

from .contract import PlantError

__all__ = ["open_plant", "select_interface", "interface_options", "read_plant_description",
           "fmi_version_of", "extract_for_run"]

#: The folders of an FMU a run never reads (FMI 2.0/3.0: the model's C sources and its
#: documentation); :func:`extract_for_run` leaves them in the zip.
NOT_RUN = ("sources/", "documentation/")


def _runtime_member(name: str) -> bool:
    return not name.startswith(NOT_RUN)


def extract_for_run(path) -> str:
    """The FMU at ``path`` unpacked into a new temporary folder (returned) for loading its binary:
    every member but those under :data:`NOT_RUN` (issue 24: the sources and documentation were
    half of what a run's start unpacked). fmpy's ``extract`` checks every member's name first, as
    before; an fmpy without its ``include`` filter unpacks everything."""
    from fmpy import extract

    try:
        return extract(str(path), include=_runtime_member)
    except TypeError as exc:  # pragma: no cover - an fmpy older than the filter
        if "include" not in str(exc):
            raise
        return extract(str(path))


def _missing_fmu_hint(path: Path) -> str:
    """What to do about a missing FMU file: build it if it is one of ours, else check the path."""
    from .build import DEFAULT_FMU, DEFAULT_FMU3  # the default FMUs fatcosim builds itself
    here = Path(os.path.abspath(path))
    if here in (Path(os.path.abspath(DEFAULT_FMU)), Path(os.path.abspath(DEFAULT_FMU3))):
        return "run `fatcosim build` to make it"
    return ("check plant.fmu: a relative path in a scenario file is taken from the scenario "
            "file's folder, one given with --set from the current directory")


_VERSIONS: dict = {}


def _file_key(path: Path) -> tuple:
    """What identifies one version of a file in this process: resolved path, size, modification time."""
    st = path.stat()
    return (str(path.resolve()), st.st_size, st.st_mtime_ns)


def _once_per_version(cache: dict, path: Path, read):
    """``read(path)``, kept in ``cache`` by the file's version (`_file_key`; at most 33 kept):
    a file is read once per process and version, and a forked child inherits the reads."""
    key = _file_key(path)
    if key not in cache:
        value = read(path)
        if len(cache) > 32:
            cache.clear()
        cache[key] = value
    return cache[key]


def fmi_version_of(path) -> str | None:
    """The ``fmiVersion`` attribute of an FMU's modelDescription.xml (None when absent).

    Read with the standard library, so that an FMU of a version fmpy would misread (FMI 1.0)
    is still recognised; once per process and file version (as :func:`_model_description`: the
    parent's check and its forked plant child share the read).

    Raises
    ------
    PlantError
        Not a zip file, or no readable modelDescription.xml in it.
    """
    path = Path(path)
    try:
        return _once_per_version(_VERSIONS, path, _read_fmi_version)
    except OSError as exc:  # the file's stat (its reading says the same in _read_fmi_version)
        raise PlantError(path, f"not a readable FMU: {exc}") from exc


def _read_fmi_version(path: Path) -> str | None:
    try:
        with zipfile.ZipFile(path) as zf, zf.open("modelDescription.xml") as fh:
            for _, elem in ElementTree.iterparse(fh, events=("start",)):
                return elem.get("fmiVersion")
    except KeyError:
        raise PlantError(path, "not an FMU: it has no modelDescription.xml") from None
    except (zipfile.BadZipFile, ElementTree.ParseError, OSError) as exc:
        raise PlantError(path, f"not a readable FMU: {exc}") from exc
    return None


_DESCRIPTIONS: dict = {}


def _model_description(path):
    """fmpy's model description of the FMU at ``path``, read once per process and file version
    (keyed by the resolved path, size and modification time; issue 24: it was read up to three
    times a process)."""
    return _once_per_version(_DESCRIPTIONS, Path(path),
                             lambda p: read_model_description(str(p), validate=False))


def read_plant_description(path):
    """The fmpy model description of a plant FMU, after the checks that need no contract.

    Raises
    ------
    PlantError
        A missing file (with the hint that fits: build ours, or check a foreign path), a
        file that is not an FMU, FMI 1.0 or an unknown ``fmiVersion`` (only 2.0 and 3.x are
        supported).
    """
    path = Path(path)
    if not path.is_file():
        raise PlantError(path, f"no such FMU file ({_missing_fmu_hint(path)})")
    version = fmi_version_of(path)
    if version is None:
        raise PlantError(path, "the model description has no fmiVersion attribute: not an FMI "
                               "2.0 or 3.0 FMU")
    if version.startswith("1."):
        raise PlantError(path, f"FMI {version} is not supported: fatcosim runs FMI 2.0 and 3.0 "
                               "FMUs (co-simulation, or FMI 2.0 Model Exchange); export the plant "
                               "from its tool as FMI 2.0 (or 3.0)")
    if version != "2.0" and not version.startswith("3."):
        raise PlantError(path, f"fmiVersion {version!r} is not an FMI version fatcosim knows "
                               "(it runs FMI 2.0 and 3.0)")
    try:
        md = _model_description(path)
    except Exception as exc:  # fmpy raises zipfile/XML errors of many kinds
        raise PlantError(path, f"not a readable FMU: {exc}") from exc
    return md


def select_interface(path, interface: str | None = None) -> str:
    """The FMI interface to drive an FMU with: ``interface`` if given ("cs" or "me"), else "cs"
    when the FMU offers co-simulation and "me" when it offers Model Exchange only. An unreadable
    FMU gives "cs" (the co-simulation wrapper then reports what is wrong with it)."""
    if interface is not None:
        if interface not in ("cs", "me"):
            raise ValueError(f"interface must be 'cs' or 'me', not {interface!r}")
        return interface
    try:
        md = _model_description(path)
    except Exception:  # reported by FMUPlant.__init__ with the file's name
        return "cs"
    if md.coSimulation is None and md.modelExchange is not None:
        return "me"
    return "cs"


def interface_options(path, interface: str = "auto", rtol: float | None = None) -> dict:
    """The keyword arguments of :func:`open_plant` for a scenario's ``[plant] interface`` ("auto", "cs"
    or "me") and ``rtol``: ``interface``, and ``rtol`` when the FMU will run as Model Exchange."""
    choice = None if interface == "auto" else interface
    options: dict = {"interface": choice}
    if rtol is not None and select_interface(path, choice) == "me":
        options["rtol"] = rtol
    return options


def open_plant(path, parameters=None, instance_name: str = "plant", *, interface: str | None = None,
               **options):
    """The plant object for an FMU, of the interface it will be driven with (loaded and checked,
    not yet instantiated).

    Parameters
    ----------
    path : path-like
        The ``.fmu`` file.
    parameters, instance_name
        As `fatcosim.plant.fmu.FMUPlant`.
    interface : {"cs", "me"} or None
        The FMI interface (:func:`select_interface`): None picks co-simulation when the FMU
        offers it, else Model Exchange.
    **options
        The other keyword arguments of `fatcosim.plant.fmu.FMUPlant` (``variables``,
        ``parameter_names``, ``environment``), and for Model Exchange those of
        `fatcosim.plant.me.MEPlant` (``rtol``, ``max_solver_steps``).

    Returns
    -------
    FMUPlant or MEPlant
        An `FMUPlant` for co-simulation, an `MEPlant` for Model Exchange.

    Raises
    ------
    PlantError
        The FMU is missing, unreadable, has not the interface, or does not meet the contract.
    """
    if select_interface(path, interface) == "me":
        from .me import MEPlant
        return MEPlant(path, parameters, instance_name, **options)
    from .fmu import FMUPlant
    return FMUPlant(path, parameters, instance_name, **options)
