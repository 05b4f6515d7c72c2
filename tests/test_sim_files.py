import os
import stat

import pytest

from fxshade.model.errors import FxshadeError
from fxshade.sim.files import (atomic_files, atomic_write, check_not_inputs, check_output_file,
                               check_output_folder, file_mode, make_folders)


@pytest.fixture
def umask():
    def set_umask(value):
        os.umask(value)
    previous = os.umask(0o022)
    yield set_umask
    os.umask(previous)


def _mode(path):
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.mark.parametrize("mask", [0o022, 0o002, 0o077])
def test_files_follow_the_umask(tmp_path, umask, mask):
    umask(mask)
    assert file_mode() == 0o666 & ~mask
    path = tmp_path / "a.txt"
    atomic_write(path, lambda file: file.write("x\n"))
    assert path.read_text() == "x\n" and _mode(path) == 0o666 & ~mask


def test_nothing_appears_unless_the_block_completes(tmp_path):
    (tmp_path / "b.txt").write_text("old\n")
    with pytest.raises(RuntimeError):
        with atomic_files([tmp_path / "a.txt", tmp_path / "b.txt"]) as (a, b):
            a.write("new\n")
            b.write("new\n")
            raise RuntimeError("disk full")
    assert os.listdir(tmp_path) == ["b.txt"] and (tmp_path / "b.txt").read_text() == "old\n"


def test_interrupted_writes_leave_no_temporary_and_no_new_folder(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with atomic_files([tmp_path / "new" / "deep" / "a.txt"]) as (a,):
            assert os.listdir(tmp_path / "new" / "deep")[0].startswith(".fxshade-")
            raise KeyboardInterrupt
    assert os.listdir(tmp_path) == []


def test_missing_folders_are_created(tmp_path):
    path = tmp_path / "x" / "y" / "a.bin"
    atomic_write(path, lambda file: file.write(b"\x00\xff"), binary=True)
    assert path.read_bytes() == b"\x00\xff"
    assert os.listdir(path.parent) == ["a.bin"]


def test_a_folder_is_not_a_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for path in (".", str(tmp_path)):
        with pytest.raises(ValueError, match=f"-o must name a file, not the folder '{path}'"):
            check_output_file(path, "-o")
        with pytest.raises(ValueError, match="--output must name a file"):
            atomic_write(path, lambda file: None)
    with pytest.raises(ValueError, match="--out must name a file, not an empty path"):
        check_output_file("", "--out")
    assert os.listdir(tmp_path) == []


def test_a_file_in_the_way_of_a_folder(tmp_path):
    (tmp_path / "f").write_text("")
    with pytest.raises(ValueError, match=r"--output: cannot create the folder of '.*f/x/a.v': "
                                         r"'.*f' is a file, not a folder"):
        check_output_file(tmp_path / "f" / "x" / "a.v")
    with pytest.raises(ValueError, match="-o must name a folder; '.*f' is a file"):
        check_output_folder(tmp_path / "f", "-o")
    assert check_output_folder(tmp_path / "new" / "dir") == str(tmp_path / "new" / "dir")
    assert not (tmp_path / "new").exists()  # a check creates nothing


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_an_unwritable_folder_is_found_before_the_work(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    with pytest.raises(ValueError, match="cannot write into"):
        check_output_file(locked / "a.txt")


def test_write_errors_name_the_users_path_not_the_temporary(tmp_path, monkeypatch):
    def full(*args, **kwargs):
        raise OSError(28, "No space left on device", "/tmp/.fxshade-abc.tmp")
    monkeypatch.setattr(os, "replace", full)
    path = tmp_path / "a.txt"
    with pytest.raises(FxshadeError) as info:
        atomic_write(path, lambda file: file.write("x"), flag="-o")
    assert str(info.value) == f"-o: cannot write {str(path)!r}: No space left on device"
    assert ".fxshade-" not in str(info.value) and os.listdir(tmp_path) == []


def test_outputs_never_overwrite_inputs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "x.json").write_text("{}")
    os.symlink("x.json", tmp_path / "link.json")
    os.mkdir("sub")
    for output in ("x.json", "./x.json", "sub/../x.json", str(tmp_path / "x.json"), "link.json"):
        with pytest.raises(ValueError, match=f"the sidecar would write '{output}' over the "
                                             f"input file 'x.json' of --config"):
            check_not_inputs([("-o", "x.v"), ("the sidecar", output)],
                             [("--model-config", None), ("--config", "x.json")])
    check_not_inputs([("-o", "y.json")], [("--config", "x.json"), ("--model-config", None)])


def test_make_folders_removes_only_what_it_made_and_only_if_empty(tmp_path):
    (tmp_path / "kept").mkdir()
    with pytest.raises(KeyboardInterrupt):
        with make_folders(tmp_path / "kept" / "a" / "b") as folder:
            assert os.path.isdir(folder)
            raise KeyboardInterrupt
    assert os.listdir(tmp_path / "kept") == []
    with pytest.raises(RuntimeError):
        with make_folders(tmp_path / "kept" / "a" / "b"):
            (tmp_path / "kept" / "a" / "note").write_text("")
            raise RuntimeError
    assert os.listdir(tmp_path / "kept" / "a") == ["note"]
    with make_folders(tmp_path / "ok"):
        pass
    assert (tmp_path / "ok").is_dir()
