"""fatcosim.atomic: a file is replaced whole or not at all, and no temporary file is left behind."""

import os
import stat

import pytest

from fatcosim.atomic import replacing, write_atomic


def test_write_atomic_replaces_the_file_and_leaves_only_it(tmp_path):
    target = tmp_path / "metrics.json"
    target.write_text("old")
    write_atomic(target, "new\n")
    assert target.read_text() == "new\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]
    write_atomic(target, b"\x00\x01")
    assert target.read_bytes() == b"\x00\x01"


def test_a_failure_while_writing_keeps_the_old_file_and_removes_the_temporary(tmp_path):
    target = tmp_path / "summary.json"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="disk full"):
        with replacing(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("disk full")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]


def test_the_named_temporary_is_used_and_the_mode_is_set(tmp_path):
    target = tmp_path / "lib.so"
    named = tmp_path / ".lib.so.tmp"
    with replacing(target, named, mode=0o755, fsync=True) as tmp:
        assert tmp == named
        tmp.write_bytes(b"elf")
        seen = sorted(p.name for p in tmp_path.iterdir())
    assert seen == [".lib.so.tmp"]  # while writing, only the temporary exists
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o755
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lib.so"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_an_unwritable_folder_is_an_oserror_and_nothing_is_written(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        with pytest.raises(OSError):
            write_atomic(ro / "x.json", "{}")
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o755)
