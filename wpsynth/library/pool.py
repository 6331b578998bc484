"""Where a library build's tasks run and how it reports: a process pool on this machine's cores
or a Dask distributed client (:class:`WorkerPool`), and the progress line with its bar and
estimate (:class:`BuildProgress`).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterable
from typing import Any

__all__ = ["BuildProgress", "WorkerPool", "clock", "progress_bar"]


class WorkerPool:
    """A process pool, or a Dask distributed client when a scheduler address is given."""

    def __init__(self, workers: int, scheduler: str | None) -> None:
        self.dask = None
        if scheduler:
            from dask.distributed import Client

            self.dask = Client(scheduler)
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"))

    def submit(self, fn: Callable, *args):
        """Run ``fn(*args)`` in a worker; a future."""
        if self.dask is not None:
            return self.dask.submit(fn, *args, pure=False)
        return self.pool.submit(fn, *args)

    def first_completed(self, futures: Iterable):
        """One of ``futures`` that has finished (waits for the first)."""
        if self.dask is not None:
            from dask.distributed import wait
        else:
            from concurrent.futures import wait
        done, _ = wait(list(futures), return_when="FIRST_COMPLETED")
        return next(iter(done))

    def as_completed(self, futures: Iterable):
        """``futures`` in the order they finish."""
        if self.dask is not None:
            from dask.distributed import as_completed

            return as_completed(list(futures))
        from concurrent.futures import as_completed

        return as_completed(list(futures))

    def close(self) -> None:
        """Shut the pool down (cancelling what has not started) or close the client."""
        if self.dask is not None:
            self.dask.close()
        else:
            self.pool.shutdown(cancel_futures=True)


def clock(seconds: float) -> str:
    """``m:ss`` (or ``h:mm:ss``) of a duration [s]."""
    sec = max(0, round(seconds))
    h, rest = divmod(sec, 3600)
    m, sec = divmod(rest, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


def progress_bar(done: int, total: int, elapsed: float, width: int = 24) -> str:
    """One line of the build's progress: bar, done/total, elapsed time and the ETA (elapsed per
    finished entry times the entries left; ``--:--`` before the first one).
    """
    frac = done / total if total else 1.0
    fill = round(width * frac)
    eta = clock(elapsed / done * (total - done)) if done else "--:--"
    return (
        f"[build] [{'#' * fill}{'.' * (width - fill)}] {done}/{total} "
        f"{100 * frac:3.0f}%  elapsed {clock(elapsed)}  ETA {eta}"
    )


class BuildProgress:
    """Reports a build on ``stream``: on a terminal, one line rewritten after a carriage return
    (the bar of :func:`progress_bar` and the last entry), other messages printed above it;
    elsewhere (logs, CI), or with a ``log`` function, the plain per-entry lines.
    """

    def __init__(self, total: int, log: Callable[[str], None] | None = None, stream: Any = None):
        self.stream = stream if stream is not None else sys.stderr
        self.tty = log is None and bool(getattr(self.stream, "isatty", lambda: False)())
        self.log = log or (lambda m: print(m, file=self.stream, flush=True))
        self.total = total
        self.t0 = time.perf_counter()
        self.shown = False
        self.done, self.last = 0, ""

    def message(self, msg: str) -> None:
        """A line that stays (above the bar on a terminal)."""
        if self.tty and self.shown:
            self.stream.write("\r\x1b[K")
        self.log(msg)
        if self.tty and self.shown:
            self._draw(self.last)

    def entry(self, done: int, line: str, name: str, ok: bool = True) -> None:
        """Entry ``done`` of ``total`` is finished: ``line`` in logs, the bar on a terminal (and
        ``line`` above it when the entry failed).
        """
        if not self.tty:
            self.log(line)
            return
        self.done, self.last = done, name
        if not ok:
            self.message(line)
        self._draw(name)

    def _draw(self, name: str) -> None:
        bar = progress_bar(self.done, self.total, time.perf_counter() - self.t0)
        self.stream.write(f"\r\x1b[K{bar}  {name}")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        """End the updating line."""
        if self.tty and self.shown:
            self.stream.write("\n")
            self.stream.flush()
            self.shown = False
