"""Progress of the long steps, for a person at a terminal and for a log alike.

:func:`progress_bar` is the one place that decides how progress is shown: on a terminal
(stderr a tty), a tqdm bar with the rate and an estimate of the time left; otherwise, so that
a log gets no ``\\r`` lines, one plain line when the step starts and one when it ends. The
commands and the report builder take their bars from here, never from tqdm directly.
"""

import sys
import time

__all__ = ["progress_bar", "on_terminal", "callback", "PlainProgress"]


def on_terminal(stream=None):
    """Whether ``stream`` (default ``sys.stderr``) is a terminal."""
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty and isatty())
    except ValueError:  # a closed stream
        return False


class PlainProgress:
    """The bar off a terminal: a line at the start and one at :meth:`close`, nothing between.

    It has the part of tqdm's interface that the library uses (``update``, ``write``,
    ``set_postfix_str``, ``close``, ``n``, ``total``, and use as a context manager), so a
    caller never asks which of the two it holds. With ``quiet`` it prints nothing at all
    but the messages given to :meth:`write`.
    """

    def __init__(self, total, desc, unit="step", file=None, quiet=False):
        self.total, self.desc, self.unit = total, desc, unit
        self.file = file
        self.quiet = quiet
        self.n = 0
        self._start = time.monotonic()
        self._closed = False
        if not quiet:
            self._print(f"{desc}: {_count(total, unit)}, started")

    def _print(self, text):
        print(text, file=sys.stderr if self.file is None else self.file, flush=True)

    def update(self, n=1):
        self.n += n

    def set_postfix_str(self, text="", refresh=True):
        pass

    def write(self, text):
        self._print(text)

    def close(self, stopped=False):
        """The end line: the steps done and the time taken, or that the work stopped."""
        if self._closed:
            return
        self._closed = True
        if not self.quiet:
            elapsed = time.monotonic() - self._start
            if stopped:
                of = "" if self.total is None else f" of {self.total:,}"
                self._print(f"{self.desc}: stopped after {_count(self.n, self.unit)}{of} "
                            f"in {elapsed:.1f} s")
            else:
                self._print(f"{self.desc}: {_count(self.n, self.unit)} done in "
                            f"{elapsed:.1f} s")

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc_value, traceback):
        self.close(stopped=exc_type is not None)


def _count(total, unit):
    if total is None:
        return f"{unit}s"
    return f"{total:,} {unit}{'' if total == 1 else 's'}"


def progress_bar(total, desc, *, unit="step", enabled=True, file=None, **tqdm_options):
    """A progress bar for ``total`` steps of the work called ``desc``.

    Parameters
    ----------
    total : int or None
        Steps expected (None if unknown: no estimate).
    desc : str
        What runs, shown before the bar, e.g. ``"fxshade report: sweep"``.
    unit : str
        What one step is (``"point"``, ``"vector"``, ``"design"``).
    enabled : bool
        If false, nothing is shown (``--no-progress``) but the messages given to ``write``.
    file : file object, optional
        Where to draw; default ``sys.stderr``.
    **tqdm_options
        Passed to ``tqdm`` when a bar is drawn (for instance ``unit_scale=True``).

    Returns
    -------
    tqdm.tqdm or PlainProgress
        A tqdm bar when ``enabled`` and ``file`` is a terminal, else a
        :class:`PlainProgress`. Either is a context manager; close it (or leave the ``with``
        block) when the work ends.
    """
    if total is not None and (isinstance(total, bool) or not isinstance(total, int)
                              or total < 0):
        raise ValueError(f"total must be an int >= 0 or None, not {total!r}")
    if enabled and on_terminal(file):
        from tqdm import tqdm
        return tqdm(total=total, desc=desc, unit=unit, file=file or sys.stderr,
                    dynamic_ncols=True, **tqdm_options)
    return PlainProgress(total, desc, unit, file, quiet=not enabled)


def callback(bar):
    """``progress(done, total)`` for ``bar``: moves it to ``done`` of ``total`` steps (the
    form of :func:`~fxshade.sim.verify.cosim.cosim_exhaustive`'s ``progress``)."""
    def progress(done, total):
        if total is not None and bar.total != total:
            bar.total = total
        if done > bar.n:
            bar.update(done - bar.n)
    return progress
