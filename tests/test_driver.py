"""The one study driver (studies/driver.py) and the exit statuses written once (exits.py).

The driver's signal, lock and engine behaviour is exercised through the studies on it
(test_group_signals, test_sweep_tune, test_tune_checkpoint, test_baselines_study, test_misuse);
these tests pin what a study gets from it without any run: how each typed error becomes a
status and one line, and that nothing is touched before the checks pass.
"""

import errno
import io
import re
from pathlib import Path

from fatcosim.exits import EXIT_BUILD, EXIT_FAILED, EXIT_INPUT, EXIT_OK
from fatcosim.studies.driver import BuildFailed, Study, StudyInputError, drive

SRC = Path(__file__).resolve().parents[1] / "src" / "fatcosim"


class _Fake(Study):
    """A study that runs nothing: ``check`` does what it is given, ``run`` records that it ran."""

    kind, what, not_written = "sweep", "the fake", "no fake.json written"

    def __init__(self, check=lambda: [], finish=lambda: EXIT_OK):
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


def test_bad_input_is_one_line_and_2_before_the_folder_is_touched(tmp_path):
    def bad():
        raise StudyInputError("a.toml: controller.k_f: must be > 0")
    study, err, out = _Fake(check=bad), io.StringIO(), tmp_path / "out"
    assert drive(study, out, stream=err) == EXIT_INPUT
    assert err.getvalue() == "error: a.toml: controller.k_f: must be > 0\n"
    assert study.calls == ["check"] and not out.exists()


def test_a_failed_build_is_3_and_adds_no_line(tmp_path):
    def build():
        raise BuildFailed()
    err, out = io.StringIO(), tmp_path / "out"
    assert drive(_Fake(check=build), out, stream=err) == EXIT_BUILD
    assert err.getvalue() == "" and not out.exists()


def test_nothing_to_do_is_0_and_makes_no_folder(tmp_path):
    study, out = _Fake(check=lambda: None), tmp_path / "out"
    assert drive(study, out, stream=io.StringIO()) == EXIT_OK
    assert study.calls == ["check"] and not out.exists()


def test_a_folder_fatcosim_did_not_write_is_refused_untouched(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    study, err = _Fake(), io.StringIO()
    assert drive(study, out, stream=err) == EXIT_INPUT
    assert err.getvalue().startswith("error: ") and "notes.txt" in err.getvalue()
    assert err.getvalue().count("\n") == 1
    assert study.calls == ["check"] and (out / "notes.txt").read_text() == "my notes"
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def test_the_study_runs_in_its_owned_folder_and_returns_its_status(tmp_path):
    study, out = _Fake(finish=lambda: EXIT_FAILED), tmp_path / "out"
    assert drive(study, out, stream=io.StringIO()) == EXIT_FAILED
    assert study.calls == ["check", "claim", "run", "finish"]
    assert (out / ".fatcosim-owner.json").is_file()


def test_a_full_disk_is_one_line_and_1(tmp_path):
    def full():
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "out" / "fake.json"))
    study, err = _Fake(finish=full), io.StringIO()
    assert drive(study, tmp_path / "out", stream=err) == EXIT_FAILED
    line = err.getvalue()
    assert line.count("\n") == 1 and "No space left on device" in line and "no fake.json written" in line
    assert study.calls[-1] == "write_failed"
