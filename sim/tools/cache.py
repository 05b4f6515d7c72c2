"""The folder of fxshade's content-addressed build cache, and publishing into it.

Builds (Verilator harnesses, cocotb simulators) are kept under :func:`cache_root`, each in a
folder named after a hash of everything that went into it; a finished build is moved into place
in one rename, so that concurrent builds of the same design never see each other's halves.
"""

import os
import shutil
from pathlib import Path

__all__ = ["cache_root", "publish"]


def cache_root(override=None):
    """The folder of cached builds.

    The first that is set of: ``override``, ``$FXSHADE_CACHE_DIR``,
    ``$XDG_CACHE_HOME/fxshade``, ``~/.cache/fxshade``. It is created if missing.
    """
    if override is not None:
        path = Path(override)
    elif os.environ.get("FXSHADE_CACHE_DIR"):
        path = Path(os.environ["FXSHADE_CACHE_DIR"])
    elif os.environ.get("XDG_CACHE_HOME"):
        path = Path(os.environ["XDG_CACHE_HOME"]) / "fxshade"
    else:
        path = Path.home() / ".cache" / "fxshade"
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ValueError(f"the build cache {str(path)!r} cannot be created ({error.strerror}); "
                         f"set FXSHADE_CACHE_DIR or --cache-dir to a writable folder") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"the build cache {str(path)!r} is not writable; set "
                         f"FXSHADE_CACHE_DIR or --cache-dir to a writable folder")
    return path


def publish(tmp, final):
    """Move the finished folder ``tmp`` to ``final``, unless a concurrent build got there."""
    try:
        os.rename(tmp, final)
    except OSError:
        if not final.is_dir():
            raise
        shutil.rmtree(tmp, ignore_errors=True)
