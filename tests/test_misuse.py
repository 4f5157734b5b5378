"""Misuse of output folders: fatcosim replaces only what it provably wrote (issue 19, items 1, 2, 8).

Every folder fatcosim makes for output holds ``.fatcosim-owner.json`` (its kind and the files
written there). A folder without one, with an invalid one, of another kind, or holding a file
it does not list is refused before any run, exit status 2, with one line naming the files; a
marked folder whose files are all listed is replaced, so the same command runs again and again
into the same --out. A full disk is one line and exit status 1, with nothing left that looks
complete. The runs are short (``run.stop_time``) and go through the "inline" engine (no Dask).
"""

from __future__ import annotations

import errno
import hashlib
import json
import shutil
import subprocess
from pathlib import Path

import pytest

from fatcosim.cli import main
from fatcosim.engine.outdir import (MARKER, OutputError, OwnedFolder, check_replaceable, clear_owned,
                                    read_marker, write_marker)

ROOT = Path(__file__).resolve().parents[1]
KE40 = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"
NAME = "4.1_ke40k"
SHORT = "run.stop_time=0.05"
COMMANDS = ("run", "report", "sweep", "tune", "baselines")


@pytest.fixture(autouse=True)
def _inline_engine(monkeypatch):
    """Every command's runs one after the other in a child process (no Dask cluster to start)."""
    monkeypatch.setenv("FATCOSIM_SCHEDULER", "inline")


def _argv(command: str, out: Path, fmu: Path, short: str = SHORT) -> list[str]:
    """A short run of ``command`` into ``out`` (for `run`, ``out`` is the root of OUT/<name>/)."""
    sets = ["--set", short, "--set", f"plant.fmu={fmu}"]
    if command == "run":
        return ["run", str(KE40), *sets, "--no-plots", "--quiet", "--out", str(out)]
    if command == "report":
        return ["report", str(KE40), "--params", str(_overlay(out, fmu, short)), "--out", str(out)]
    if command == "sweep":
        return ["sweep", str(KE40), "--grid", "controller.k_f=30,40", *sets, "--out", str(out)]
    if command == "tune":
        return ["tune", str(KE40), "--param", "controller.k_f=10:300:log", "--param", "controller.K3[0]=1:20",
                "--budget", "4", "--popsize", "2", *sets, "--out", str(out)]
    return ["baselines", str(ROOT / "scenarios" / "baselines"), "--only", "bias", "--out", str(out)]


def _overlay(out: Path, fmu: Path, short: str) -> Path:
    """`report` has no --set: the same overrides as a --params overlay beside ``out``."""
    key, value = short.split("=")
    path = out.parent / f"{out.name}-overlay.toml"
    path.write_text(f'"{key}" = {value}\n"plant.fmu" = "{fmu}"\n')
    return path


def _target(command: str, out: Path) -> Path:
    """The folder the command replaces: OUT/<name>/ for `run`, OUT itself otherwise."""
    return out / NAME if command == "run" else out


def _snapshot(folder: Path) -> dict[str, str]:
    """Every file below ``folder`` (relative path -> sha256 of its bytes; links by their target)."""
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_symlink():
            out[str(p.relative_to(folder))] = "-> " + str(p.readlink())
        elif p.is_file():
            out[str(p.relative_to(folder))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def _one_error_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


# --------------------------------------------------------------------------- the reproductions


def test_report_keeps_a_folder_that_merely_holds_report_md(tmp_path, plant_fmu, capsys):
    """Issue 19 item 1: X/Documents/thesis.tex + X/report.md; main deleted X/Documents and exited 0."""
    x = tmp_path / "X"
    (x / "Documents").mkdir(parents=True)
    (x / "Documents" / "thesis.tex").write_text("t\n")
    (x / "report.md").write_text("#\n")
    before = _snapshot(x)
    assert main(_argv("report", x, plant_fmu)) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert str(x) in line and "Documents/thesis.tex" in line and "report.md" in line
    assert _snapshot(x) == before


def test_report_into_a_folder_of_tracked_files(tmp_path, plant_fmu, capsys):
    """Issue 19 item 1: `report --out docs` deleted the 20 tracked files of docs/ (here a copy of it)."""
    docs = tmp_path / "docs"
    shutil.copytree(ROOT / "docs", docs)
    before = _snapshot(docs)
    assert len(before) >= 20
    assert main(_argv("report", docs, plant_fmu)) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert f"and {len(before) - 5} more" in line  # five named, the rest counted
    assert _snapshot(docs) == before


def test_run_keeps_the_users_files_beside_a_runs_files(tmp_path, plant_fmu, capsys):
    """Issue 19 item 2: OUT/<name>/ with metrics.json + the user's notes.txt and sub/keep.txt."""
    folder = tmp_path / "out" / NAME
    (folder / "sub").mkdir(parents=True)
    (folder / "metrics.json").write_text("{}\n")
    (folder / "notes.txt").write_text("mine\n")
    (folder / "sub" / "keep.txt").write_text("mine too\n")
    before = _snapshot(folder)
    assert main(_argv("run", tmp_path / "out", plant_fmu)) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert "notes.txt" in line and "sub/keep.txt" in line and "metrics.json" in line
    assert _snapshot(folder) == before


def test_run_keeps_a_result_csv_with_notes_and_a_file_beside(tmp_path, plant_fmu, capsys):
    """OUT/4.1_ke40k/{notes.txt, result.csv} and OUT/mine.txt: all three kept, exit 2."""
    out = tmp_path / "out"
    (out / NAME).mkdir(parents=True)
    (out / NAME / "notes.txt").write_text("notes\n")
    (out / NAME / "result.csv").write_text("time\n0\n")
    (out / "mine.txt").write_text("beside\n")
    before = _snapshot(out)
    assert main(_argv("run", out, plant_fmu)) == 2
    _one_error_line(capsys.readouterr().err)
    assert _snapshot(out) == before


@pytest.mark.parametrize("command, name", [("sweep", "sweep.csv"), ("tune", "history.csv")])
def test_sweep_and_tune_keep_the_users_csv(tmp_path, plant_fmu, capsys, command, name):
    """Issue 19 item 2: sweep and tune overwrote a user's sweep.csv / history.csv."""
    out = tmp_path / "out"
    out.mkdir()
    (out / name).write_text("the user's own table\n")
    assert main(_argv(command, out, plant_fmu)) == 2
    assert name in _one_error_line(capsys.readouterr().err)
    assert (out / name).read_text() == "the user's own table\n"
    assert sorted(p.name for p in out.iterdir()) == [name]  # no marker, nothing else written


# --------------------------------------------------------------------------- the rules, for every command


@pytest.mark.parametrize("command", COMMANDS)
def test_a_folder_fatcosim_did_not_write_is_refused(tmp_path, plant_fmu, capsys, command):
    out = tmp_path / "out"
    target = _target(command, out)
    target.mkdir(parents=True)
    (target / "notes.txt").write_text("mine\n")
    assert main(_argv(command, out, plant_fmu)) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert str(target) in line and "notes.txt" in line and MARKER in line
    assert _snapshot(target) == {"notes.txt": hashlib.sha256(b"mine\n").hexdigest()}


@pytest.mark.parametrize("command", COMMANDS)
def test_the_same_command_again_replaces_its_own_folder(tmp_path, plant_fmu, capsys, command):
    """The README's main command is run again and again into the same --out, with no flag: the
    second run replaces the first one's folder (a file only the first one wrote is gone)."""
    out = tmp_path / "out"
    first = main(_argv(command, out, plant_fmu))
    assert first in (0, 1)  # 1: a tune whose short runs never reach the evaluation window
    target = _target(command, out)
    marker = read_marker(target)
    assert marker["kind"] == ("run" if command in ("run",) else command)
    written = {str(p.relative_to(target)) for p in target.rglob("*") if p.is_file() and p.name != MARKER}
    assert written and written <= marker["files"]
    listed_stale = "stale-from-an-earlier-version.txt"  # listed by the marker: fatcosim's to remove
    (target / listed_stale).write_text("x\n")
    write_marker(target, marker["kind"], marker["files"] | {listed_stale})
    capsys.readouterr()
    assert main(_argv(command, out, plant_fmu)) == first
    assert "error:" not in capsys.readouterr().err
    assert not (target / listed_stale).exists()
    assert listed_stale not in read_marker(target)["files"]


@pytest.mark.parametrize("command", COMMANDS)
def test_a_file_or_a_link_where_the_folder_goes_is_refused(tmp_path, plant_fmu, capsys, command):
    out = tmp_path / "out"
    target = _target(command, out)
    target.parent.mkdir(parents=True, exist_ok=True)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "precious.txt").write_text("p\n")
    target.symlink_to(elsewhere, target_is_directory=True)
    assert main(_argv(command, out, plant_fmu)) == 2
    assert "not a folder" in _one_error_line(capsys.readouterr().err)
    assert target.is_symlink() and (elsewhere / "precious.txt").read_text() == "p\n"
    target.unlink()
    target.write_text("a file\n")
    assert main(_argv(command, out, plant_fmu)) == 2
    assert "not a folder" in _one_error_line(capsys.readouterr().err)
    assert target.read_text() == "a file\n"


def _marked_run_folder(root: Path, files: list, extra: dict | None = None, raw: str | None = None) -> Path:
    folder = root / NAME
    folder.mkdir(parents=True)
    (folder / "metrics.json").write_text("{}\n")
    data = {"written_by": "fatcosim", "kind": "run", "version": "0", "files": files, **(extra or {})}
    (folder / MARKER).write_text(raw if raw is not None else json.dumps(data))
    return folder


def test_a_listed_file_that_is_gone_is_fine(tmp_path, plant_fmu):
    folder = _marked_run_folder(tmp_path / "out", ["metrics.json", "result.csv", "force.png"])
    assert main(_argv("run", tmp_path / "out", plant_fmu)) == 0
    assert (folder / "result.csv").is_file() and json.loads((folder / "metrics.json").read_text())["steps"] == 50


@pytest.mark.parametrize("raw", ["{not json", "[]", '{"kind": "run", "files": ["metrics.json"]}',
                                 '{"written_by": "fatcosim", "kind": "run", "files": "metrics.json"}',
                                 '{"written_by": "fatcosim", "kind": "fridge", "files": ["metrics.json"]}'])
def test_an_invalid_marker_is_never_trusted(tmp_path, plant_fmu, capsys, raw):
    folder = _marked_run_folder(tmp_path / "out", [], raw=raw)
    before = _snapshot(folder)
    assert main(_argv("run", tmp_path / "out", plant_fmu)) == 2
    assert "not a valid fatcosim marker" in _one_error_line(capsys.readouterr().err)
    assert _snapshot(folder) == before


@pytest.mark.parametrize("escape", ["../../outside.txt", "ABSOLUTE", "sub/../../outside.txt"])
def test_a_marker_pointing_outside_its_folder_is_refused(tmp_path, plant_fmu, capsys, escape):
    outside = tmp_path / "outside.txt"
    outside.write_text("not yours\n")
    listed = str(outside) if escape == "ABSOLUTE" else escape
    folder = _marked_run_folder(tmp_path / "out", ["metrics.json", listed])
    before = _snapshot(folder)
    assert main(_argv("run", tmp_path / "out", plant_fmu)) == 2
    assert "not a plain path inside the folder" in _one_error_line(capsys.readouterr().err)
    assert outside.read_text() == "not yours\n" and _snapshot(folder) == before


def test_a_listed_name_that_is_now_a_link_is_not_ours(tmp_path):
    """A listed file the user replaced by a link (fatcosim writes only plain files) is in the way."""
    outside = tmp_path / "outside.txt"
    outside.write_text("not yours\n")
    folder = _marked_run_folder(tmp_path / "out", ["metrics.json", "result.csv"])
    (folder / "result.csv").symlink_to(outside)
    with pytest.raises(OutputError, match="result.csv"):
        check_replaceable(folder, "run")
    with pytest.raises(OutputError):
        clear_owned(folder, "run")
    assert outside.read_text() == "not yours\n" and (folder / "result.csv").is_symlink()


def test_a_folder_of_another_kind_is_refused(tmp_path, plant_fmu, capsys):
    sweep = tmp_path / "sw"
    OwnedFolder(sweep, "sweep").path("sweep.csv").write_text("point\n")
    assert main(_argv("tune", sweep, plant_fmu)) == 2
    assert "a fatcosim sweep folder, not a tune folder" in _one_error_line(capsys.readouterr().err)
    assert (sweep / "sweep.csv").read_text() == "point\n"


def test_owned_folder_lists_a_file_before_it_is_written(tmp_path):
    owned = OwnedFolder(tmp_path / "o", "sweep")
    path = owned.path("sweep.csv", ".tmp")
    assert not path.exists() and {"sweep.csv", "sweep.csv.tmp"} <= read_marker(owned.folder)["files"]
    path.write_text("x\n")
    (owned.folder / "user.txt").write_text("u\n")
    with pytest.raises(OutputError, match="user.txt"):
        OwnedFolder(owned.folder, "sweep")
    assert OwnedFolder(owned.folder, "sweep", resume=True).files >= {"sweep.csv"}  # resume keeps, deletes nothing
    assert path.read_text() == "x\n" and (owned.folder / "user.txt").is_file()
    (owned.folder / "user.txt").unlink()
    OwnedFolder(owned.folder, "sweep")  # all listed: emptied
    assert sorted(p.name for p in owned.folder.iterdir()) == [MARKER]


def test_tune_resume_needs_a_tune_folder_fatcosim_wrote(tmp_path, capsys):
    folder = tmp_path / "t"
    folder.mkdir()
    (folder / "checkpoint.pkl").write_bytes(b"not a checkpoint")
    assert main(["tune", "--resume", str(folder)]) == 2
    _one_error_line(capsys.readouterr().err)
    assert (folder / "checkpoint.pkl").read_bytes() == b"not a checkpoint"


# --------------------------------------------------------------------------- a full disk


@pytest.fixture
def small_disk(tmp_path):
    """A 256 KiB tmpfs: a second of samples (about 420 KB of result.csv) does not fit."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)], capture_output=True,
                       text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {r.stderr.strip() or r.returncode}")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)], check=False)


def _no_space(err: str) -> None:
    line = _one_error_line(err)
    assert "No space left on device" in line


@pytest.mark.parametrize("command", ["run", "report", "sweep"])
def test_a_full_disk_is_one_line_and_nothing_looks_complete(small_disk, plant_fmu, capsys, command):
    out = small_disk / "out"
    argv = _argv(command, out, plant_fmu, short="run.stop_time=1.0")
    if command == "report":  # its overlay off the small disk
        argv[argv.index("--params") + 1] = str(_overlay(small_disk.parent / "rep", plant_fmu, "run.stop_time=1.0"))
    if command == "sweep":
        argv.append("--keep-traces")  # the members' result.csv do not fit
    assert main(argv) == 1
    _no_space(capsys.readouterr().err)
    found = {str(p.relative_to(small_disk)) for p in small_disk.rglob("*")}
    assert not any(".part-" in f for f in found), found  # the temporary folder removed
    assert not any(f.endswith(("metrics.json", "summary.json", "sweep.json", "report.md")) for f in found), found
    if command in ("run", "report"):
        assert not _target(command, out).exists()


def test_a_full_disk_in_tune_and_baselines_is_one_line(tmp_path, plant_fmu, capsys, monkeypatch):
    """ENOSPC from the writers of tune (history.csv) and the baselines study (its figures)."""
    import fatcosim.studies.baselines as baselines
    import fatcosim.studies.tune as tune

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", "history.csv")
    monkeypatch.setattr(tune, "_write_history", full)
    assert main(_argv("tune", tmp_path / "t", plant_fmu)) == 1
    _no_space(capsys.readouterr().err)
    assert not (tmp_path / "t" / "tune.json").exists()
    monkeypatch.setattr(baselines, "noise_figure", full)
    monkeypatch.setattr(baselines, "delay_figure", full)
    monkeypatch.setattr(baselines, "tables_markdown", full)
    assert main(_argv("baselines", tmp_path / "b", plant_fmu)) == 1
    _no_space(capsys.readouterr().err)
    assert not (tmp_path / "b" / "summary.json").exists()


def test_a_full_disk_no_command_caught_is_still_one_line(monkeypatch, capsys):
    import fatcosim.cli as cli

    def full(args):
        raise OSError(errno.ENOSPC, "No space left on device", "somewhere.csv")
    monkeypatch.setattr(cli, "_cmd_compare", full)
    assert main(["compare", "a", "b"]) == 1
    line = _one_error_line(capsys.readouterr().err)
    assert "fatcosim compare" in line and "somewhere.csv" in line
