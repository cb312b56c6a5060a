"""The one atomic writer: permissions of the user's umask, nothing half-written on failure."""

from __future__ import annotations

import os
import stat

import pytest

from symhop.io import staged_directory, umask, write_bytes, write_text


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_written_files_get_the_umask_mode_not_the_private_temporary_one(tmp_path):
    old = os.umask(0o027)
    try:
        assert umask() == 0o027
        path = write_text(tmp_path / "sub" / "a.txt", "hello")
        assert path.read_text() == "hello" and _mode(path) == 0o640
        assert _mode(write_bytes(tmp_path / "b.bin", b"\x00\x01")) == 0o640
    finally:
        os.umask(old)


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    path = write_text(tmp_path / "a.json", "old")
    with pytest.raises(TypeError):
        write_text(path, b"new")  # type: ignore[arg-type]  # bytes into a text file
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]


def test_staged_directory_appears_whole_or_not_at_all(tmp_path):
    target = tmp_path / "out"
    with pytest.raises(RuntimeError, match="half"):
        with staged_directory(target) as stage:
            write_text(stage / "one.c", "int x;")
            raise RuntimeError("half way")
    assert not target.exists() and list(tmp_path.iterdir()) == []
    with staged_directory(target) as stage:
        write_text(stage / "one.c", "int x;")
    assert [p.name for p in target.iterdir()] == ["one.c"]
    assert _mode(target) == 0o777 & ~umask()


def test_staged_directory_refuses_an_existing_folder_unless_told_to_replace_it(tmp_path):
    target = tmp_path / "out"
    target.mkdir()
    write_text(target / "mine.txt", "keep")
    with pytest.raises(FileExistsError, match="already exists"):
        with staged_directory(target):
            pass
    assert (target / "mine.txt").read_text() == "keep"
    with staged_directory(target, overwrite=True) as stage:
        write_text(stage / "new.txt", "new")
    assert [p.name for p in target.iterdir()] == ["new.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_write_into_the_temporary_of_another_is_no_output_of_its_own(tmp_path):
    # a trajectory saved (atomically) into the temporary of a command's outputs: only the
    # command's output is in place when an interrupt comes after it
    from symhop import interrupt
    from symhop.io import atomic_path

    out = tmp_path / "o.npz"
    with interrupt.handling():
        with atomic_path(out) as tmp:
            write_bytes(tmp, b"data")
            assert interrupt.written() == []
        assert interrupt.written() == [out]
    assert out.read_bytes() == b"data" and list(tmp_path.iterdir()) == [out]
