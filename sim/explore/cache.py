"""The results of finished points, kept on disk so that a sweep resumes where it stopped.

Each point's results are one JSON file ``<key>.json`` in the cache folder, written to a
temporary file in the same folder and renamed into place (a reader never sees half a file; a
run killed mid-write leaves at most a ``.tmp`` file, never a damaged entry). The key is a hash
of everything the results depend on: the design, the point's configuration, every metric's
settings (fragment counts, seeds, targets, the synthesis tools' versions), the source of the
model and the RTL (:func:`~fxshade.sim.tools.cache.source_hash`) and of this package. A
change of any of them misses the cache; nothing stale is ever read.
"""

import hashlib
import json
import os
import tempfile
from functools import lru_cache
from pathlib import Path

from fxshade.sim.tools.cache import cache_root, source_hash

__all__ = ["PointCache", "point_key", "explore_source_hash"]


@lru_cache(maxsize=1)
def explore_source_hash():
    """A hash of this package's source (every ``.py`` file, its name and text): the code of
    the metrics, which :func:`~fxshade.sim.tools.cache.source_hash` does not cover."""
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(f"{path.name}\0".encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:24]


def point_key(design, point, settings):
    """The cache key of ``point`` of ``design`` under the metric ``settings``
    (:func:`~fxshade.sim.explore.metrics.metric_settings`): 32 hex digits."""
    material = json.dumps({"design": design, "point": point, "metrics": settings,
                           "source": source_hash(), "explore": explore_source_hash()},
                          sort_keys=True)
    return hashlib.sha256(material.encode()).hexdigest()[:32]


class PointCache:
    """The folder of cached point results.

    Parameters
    ----------
    folder : path-like, optional
        Default: ``explore/`` under :func:`~fxshade.sim.tools.cache.cache_root`
        (``$FXSHADE_CACHE_DIR``, ...). Created if missing.

    Raises
    ------
    ValueError
        If the folder cannot be created or written.
    """

    def __init__(self, folder=None):
        if folder is None:
            folder = cache_root() / "explore"
        self.folder = Path(folder)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise ValueError(f"--cache-dir: cannot create {str(self.folder)!r} "
                             f"({error.strerror})") from None
        if not os.access(self.folder, os.W_OK | os.X_OK):
            raise ValueError(f"--cache-dir: {str(self.folder)!r} is not writable")

    def _path(self, key):
        return self.folder / f"{key}.json"

    def get(self, key):
        """The results cached under ``key``, or None (a missing or unreadable entry)."""
        try:
            data = json.loads(self._path(key).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        if not isinstance(data, dict) or data.get("key") != key or \
                not isinstance(data.get("results"), dict):
            return None
        return data["results"]

    def put(self, key, results, *, point=None):
        """Keep ``results`` under ``key``, atomically; ``point`` is stored beside them for a
        person reading the folder."""
        text = json.dumps({"key": key, "point": point, "results": results}, sort_keys=True)
        with tempfile.NamedTemporaryFile("w", dir=self.folder, prefix=".point-",
                                         suffix=".tmp", delete=False,
                                         encoding="utf-8") as file:
            try:
                file.write(text)
            except BaseException:
                file.close()
                os.unlink(file.name)
                raise
        os.replace(file.name, self._path(key))

    def __len__(self):
        return sum(1 for _ in self.folder.glob("*.json"))
