"""Atomic writes: the whole file or the old one, and clear errors for unwritable paths."""

import pytest

from fmireach.errors import InputError
from fmireach.files import write_atomically


def test_write_replaces_the_whole_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "r.json"
    path.write_text("old")
    write_atomically(path, "new text", "--report")
    assert path.read_text() == "new text"
    write_atomically(path, b"\x00bytes", "--report")
    assert path.read_bytes() == b"\x00bytes"
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]


def test_missing_directory_is_an_input_error_naming_the_option(tmp_path):
    with pytest.raises(InputError, match=r"--junit .*cannot be written"):
        write_atomically(tmp_path / "missing" / "j.xml", "x", "--junit")


def test_a_directory_in_the_way_leaves_nothing_behind(tmp_path):
    (tmp_path / "taken").mkdir()
    with pytest.raises(InputError, match="--summary"):
        write_atomically(tmp_path / "taken", "x", "--summary")
    assert [p.name for p in tmp_path.iterdir()] == ["taken"]


def test_ctrl_c_while_writing_keeps_the_old_file_and_leaves_no_temporary(tmp_path, monkeypatch):
    path = tmp_path / "r.json"
    path.write_text("old")

    def interrupted(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr("fmireach.files.os.replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_atomically(path, "new text", "--report")
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["r.json"]
