"""The build cache's folder: where it is, and a clear refusal where it cannot be."""


import pytest

from fxshade.sim.tools.cache import cache_root


def test_cache_dir_resolution(tmp_path, monkeypatch):
    monkeypatch.setenv("FXSHADE_CACHE_DIR", str(tmp_path / "explicit"))
    assert cache_root() == tmp_path / "explicit"
    monkeypatch.delenv("FXSHADE_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_root() == tmp_path / "xdg" / "fxshade"
    assert cache_root(tmp_path / "given") == tmp_path / "given"


def test_an_unusable_cache_folder_is_refused_by_name(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("FXSHADE_CACHE_DIR", str(blocker / "cache"))
    with pytest.raises(ValueError, match="cannot be created.*FXSHADE_CACHE_DIR"):
        cache_root()


def test_an_unusable_cache_folder_is_one_line_from_the_cli(tmp_path, monkeypatch, capsys):
    from fxshade.sim.cli import main
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("FXSHADE_CACHE_DIR", str(blocker / "cache"))
    assert main(["cosim", "--count", "10", "--cos-frac", "6", "--n-bits", "4"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "the build cache" in err and "Traceback" not in err
