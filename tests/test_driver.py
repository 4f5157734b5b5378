"""The one study driver (studies/driver.py) and the exit statuses written once (exits.py).

The driver's signal, lock and engine behaviour is exercised through the studies on it
(test_group_signals, test_sweep_tune, test_tune_checkpoint, test_baselines_study, test_misuse);
these tests pin what a study gets from it without any run: which typed error (one line) or
outcome comes back, and that nothing is touched before the checks pass; and that only the
command lines turn an outcome or an error into an exit status.
"""

import ast
import errno
import inspect
import io
import re
from pathlib import Path

import pytest

from fatcosim import cli
from fatcosim.exits import EXIT_BUILD, EXIT_FAILED, EXIT_INPUT, EXIT_OK
from fatcosim.outcome import Outcome, WriteFailed
from fatcosim.studies.driver import BuildFailed, Study, StudyInputError, drive

SRC = Path(__file__).resolve().parents[1] / "src" / "fatcosim"


class _Fake(Study):
    """A study that runs nothing: ``check`` does what it is given, ``run`` records that it ran."""

    kind, what, not_written = "sweep", "the fake", "no fake.json written"

    def __init__(self, check=lambda: [], finish=lambda: Outcome(Path("x"))):
        self._check, self._finish = check, finish
        self.calls = []

    def check(self, stream):
        self.calls.append("check")
        return self._check()

    def claim(self, owned):
        self.calls.append("claim")
        owned.claim("fake.json")

    def run(self, engine, done):
        self.calls.append("run")
        return None

    def finish(self, done, stream):
        self.calls.append("finish")
        return self._finish()

    def write_failed(self):
        self.calls.append("write_failed")


def test_exit_statuses_are_assigned_in_exits_py_only():
    assigned = re.compile(r"^\s*EXIT_[A-Z]+(\s*,\s*EXIT_[A-Z]+)*\s*=", re.M)
    where = [str(p.relative_to(SRC)) for p in SRC.rglob("*.py") if assigned.search(p.read_text())]
    assert where == ["exits.py"]
    assert (EXIT_OK, EXIT_FAILED, EXIT_INPUT, EXIT_BUILD) == (0, 1, 2, 3)


#: The command lines, the only modules that may turn an outcome into an exit status: cli.py, and
#: export/cli.py, the argparse function of `fatcosim export` (it runs no study and returns no
#: outcome: an export is one file, written or refused). engine/interrupt.py defines 128 + signal.
STATUS_MODULES = {"cli.py", "export/cli.py"}
#: Outside the command lines, ``exit_status`` names only these (neither chooses a command's status):
#: the definition of 128 + signal, and the attribute that mirrors `fatcosim run`'s status for API
#: users (api.SimulationError).
EXIT_STATUS_NAMED = {"engine/interrupt.py", "api.py"}


def _uses(path: Path):
    """(imports fatcosim.exits, names ``exit_status``) of one module, from its syntax tree."""
    tree = ast.parse(path.read_text())
    imports_exits = any(isinstance(n, ast.ImportFrom) and (n.module or "").split(".")[-1] == "exits"
                        or isinstance(n, ast.Import) and any(a.name.endswith(".exits") for a in n.names)
                        for n in ast.walk(tree))
    names_status = any(isinstance(n, ast.Attribute) and n.attr == "exit_status"
                       or isinstance(n, ast.Name) and n.id == "exit_status"
                       or isinstance(n, (ast.alias, ast.FunctionDef)) and n.name == "exit_status"
                       for n in ast.walk(tree))
    return imports_exits, names_status


def test_only_the_command_lines_turn_an_outcome_into_an_exit_status():
    uses = {str(p.relative_to(SRC)): _uses(p) for p in SRC.rglob("*.py")}
    assert {m for m, (ex, _) in uses.items() if ex} == STATUS_MODULES
    assert {m for m, (_, st) in uses.items() if st} == {"cli.py"} | EXIT_STATUS_NAMED
    # the library functions of the commands return an Outcome (or raise), never an int
    from fatcosim.engine.batch import run_batch
    from fatcosim.studies.baselines import run_study
    from fatcosim.studies.report import generate_report
    from fatcosim.studies.sweep import run_sweep
    from fatcosim.studies.tune import run_tune, run_verify
    for f in (drive, run_batch, run_study, generate_report, run_sweep, run_tune, run_verify):
        assert inspect.signature(f).return_annotation == "Outcome", f.__qualname__


@pytest.mark.parametrize("outcome, status", [
    (Outcome(Path("x"), 3, 3), 0), (Outcome(None), 0), (Outcome(Path("x"), 3, 3, failed=1), 1),
    (Outcome(Path("x"), 3, 2, failed=1, lost=1, complete=False), 1), (Outcome(Path("x"), complete=False), 1),
    (Outcome(Path("x"), 3, 1, signum=2, complete=False), 130), (Outcome(Path("x"), 3, 3, signum=15), 143),
    (Outcome(Path("x"), 3, 3, failed=2, signum=2), 130)])
def test_cli_maps_an_outcome_to_its_status(outcome, status):
    assert cli._status(outcome) == status


@pytest.mark.parametrize("error, signum, status, line", [
    (StudyInputError("a.toml: k_f: must be > 0"), None, 2, "error: a.toml: k_f: must be > 0\n"),
    (BuildFailed(), None, 3, ""), (WriteFailed("error: out: writing failed (full)"), None, 1,
                                   "error: out: writing failed (full)\n"),
    (StudyInputError("the engine could not start"), 15, 143, "error: the engine could not start\n")])
def test_cli_maps_a_typed_error_to_its_status_and_one_line(error, signum, status, line, capsys):
    error.signum = signum
    assert cli._error_status(error) == status
    assert capsys.readouterr().err == line


def test_bad_input_is_one_line_and_raised_before_the_folder_is_touched(tmp_path):
    def bad():
        raise StudyInputError("a.toml: controller.k_f: must be > 0")
    study, err, out = _Fake(check=bad), io.StringIO(), tmp_path / "out"
    with pytest.raises(StudyInputError) as exc:
        drive(study, out, stream=err)
    assert str(exc.value) == "a.toml: controller.k_f: must be > 0" and exc.value.signum is None
    assert err.getvalue() == ""
    assert study.calls == ["check"] and not out.exists()


def test_a_failed_build_is_raised_and_adds_no_line(tmp_path):
    def build():
        raise BuildFailed()
    err, out = io.StringIO(), tmp_path / "out"
    with pytest.raises(BuildFailed):
        drive(_Fake(check=build), out, stream=err)
    assert err.getvalue() == "" and not out.exists()


def test_nothing_to_do_is_an_outcome_without_a_folder(tmp_path):
    study, out = _Fake(check=lambda: None), tmp_path / "out"
    outcome = drive(study, out, stream=io.StringIO())
    assert outcome.folder is None and outcome.ok and cli._status(outcome) == EXIT_OK
    assert study.calls == ["check"] and not out.exists()


def test_a_folder_fatcosim_did_not_write_is_refused_untouched(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    study, err = _Fake(), io.StringIO()
    with pytest.raises(StudyInputError) as exc:
        drive(study, out, stream=err)
    assert "notes.txt" in str(exc.value) and "\n" not in str(exc.value) and err.getvalue() == ""
    assert study.calls == ["check"] and (out / "notes.txt").read_text() == "my notes"
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def test_the_study_runs_in_its_owned_folder_and_returns_its_outcome(tmp_path):
    mine = Outcome(tmp_path / "out", 4, 4, failed=1)
    study, out = _Fake(finish=lambda: mine), tmp_path / "out"
    assert drive(study, out, stream=io.StringIO()) is mine
    assert mine.signum is None and cli._status(mine) == EXIT_FAILED
    assert study.calls == ["check", "claim", "run", "finish"]
    assert (out / ".fatcosim-owner.json").is_file()


def test_a_second_study_into_a_locked_folder_is_refused(tmp_path):
    out = tmp_path / "out"
    inner = {}

    def nested():  # the check of the first study starts a second into the same folder
        with pytest.raises(StudyInputError) as exc:
            drive(_Fake(), out, stream=io.StringIO())
        inner["line"] = str(exc.value)
        return None
    drive(_Fake(check=nested), out, stream=io.StringIO())
    assert str(out) in inner["line"] and "\n" not in inner["line"]


def test_a_full_disk_is_one_line_raised(tmp_path):
    def full():
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "out" / "fake.json"))
    study, err = _Fake(finish=full), io.StringIO()
    with pytest.raises(WriteFailed) as exc:
        drive(study, tmp_path / "out", stream=err)
    line = str(exc.value)
    assert err.getvalue() == "" and "\n" not in line and line.startswith("error: ")
    assert "No space left on device" in line and "no fake.json written" in line
    assert study.calls[-1] == "write_failed"


class _StagedFake(_Fake):
    """A staged study (as the report): it writes ``fake.json`` (its summary) in its temporary folder."""

    kind, staged = "report", True

    def __init__(self, text="new", **kw):
        super().__init__(**kw)
        self.text = text

    def claim(self, owned):  # a staged study lists nothing: the commit lists what is there
        self.calls.append("claim")

    def begin(self, staged, stream):
        self.work = staged.path

    def finish(self, done, stream):
        self.calls.append("finish")
        outcome = self._finish()
        (self.work / "fake.json").write_text(self.text)
        return outcome

    def whole(self):
        return (self.work / "fake.json").is_file()


def test_a_staged_study_replaces_its_earlier_folder_whole_only_when_whole(tmp_path):
    out = tmp_path / "rep"
    first = drive(_StagedFake("first"), out, stream=io.StringIO())
    assert first.ok and (out / "fake.json").read_text() == "first" and (out / ".fatcosim-owner.json").is_file()
    # a second whose write fails (a full disk): one line raised, the earlier folder untouched
    def full():
        raise OSError(errno.ENOSPC, "No space left on device", str(out / "fake.json"))
    with pytest.raises(WriteFailed) as exc:
        drive(_StagedFake(finish=full), out, stream=io.StringIO())
    assert "No space left on device" in str(exc.value) and "\n" not in str(exc.value)
    assert (out / "fake.json").read_text() == "first"
    # one that ends without its summary (nothing ran): the earlier folder stays as it was
    nothing = _StagedFake()
    nothing.whole = lambda: False
    drive(nothing, out, stream=io.StringIO())
    assert (out / "fake.json").read_text() == "first"
    # a whole one replaces it; no temporary folder is left beside it
    assert drive(_StagedFake("second"), out, stream=io.StringIO()).ok
    assert (out / "fake.json").read_text() == "second"
    assert sorted(p.name for p in tmp_path.iterdir()) == [".rep.lock", "rep"]


def test_a_staged_study_never_replaces_a_folder_fatcosim_did_not_write(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "report.md").write_text("my report")
    study = _StagedFake()
    with pytest.raises(StudyInputError, match="mine"):
        drive(study, out, stream=io.StringIO())
    assert study.calls == ["check"] and sorted(p.name for p in out.iterdir()) == ["report.md"]


def test_a_signal_during_the_checks_of_a_staged_study_touches_nothing(tmp_path):
    import os
    import signal

    def check():
        os.kill(os.getpid(), signal.SIGINT)  # recorded by the driver, never fatal
        return []
    study, err, out = _StagedFake(check=check), io.StringIO(), tmp_path / "rep"
    study.stopped_before = "stopped before any run started"
    outcome = drive(study, out, stream=err)
    assert outcome.signum == signal.SIGINT and not outcome.complete and cli._status(outcome) == 130
    assert err.getvalue() == "SIGINT: stopped before any run started\n"
    assert study.calls == ["check"] and not out.exists()
