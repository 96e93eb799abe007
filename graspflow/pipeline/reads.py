"""Undeclared reads: while a stage runs, opening a file in another stage's output folder that the stage did not
declare as an input is an error, so that staleness and provenance see every input.

An audit hook (``sys.addaudithook``) watches ``open`` in the stage's process. It is off unless the environment
sets ``GRASPFLOW_CHECK_READS=1`` (the test suite does): it costs a path comparison per file opened. Reads in
worker processes are not watched.
"""

from __future__ import annotations

import os
import sys
import threading
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from graspflow.errors import ArtifactError

_watch = threading.local()  # the running stage's watch, per thread
_hooked = False


class UndeclaredRead(ArtifactError):
    """A stage opened another stage's output that it did not declare."""


def _on_open(event: str, args: tuple) -> None:
    if event != "open":
        return
    watch = getattr(_watch, "current", None)
    if watch is None or not isinstance(args[0], str | os.PathLike):
        return
    mode = args[1] if len(args) > 1 and isinstance(args[1], str) else "r"
    if any(flag in mode for flag in "wax+"):
        return
    stage, watched, allowed = watch
    path = os.path.abspath(os.fspath(args[0]))
    if any(path == a or path.startswith(a + os.sep) for a in allowed):
        return
    if any(path.startswith(root + os.sep) for root in watched):
        _watch.current = None  # the error's own handling may open files
        raise UndeclaredRead(f"{path}: the {stage} stage read it without declaring it as an input")


@contextmanager
def declared_reads(stage: str, watched: Iterable[Path], allowed: Iterable[Path]) -> Iterator[None]:
    """While the block runs (the stage ``stage``), reading a file under a ``watched`` folder is an error unless it
    is, or lies in, an ``allowed`` path. Does nothing unless checks are enabled."""
    global _hooked
    if os.environ.get("GRASPFLOW_CHECK_READS") != "1":
        yield
        return
    if not _hooked:
        sys.addaudithook(_on_open)
        _hooked = True
    previous = getattr(_watch, "current", None)
    _watch.current = (
        stage,
        tuple(os.path.abspath(p) for p in watched),
        tuple(os.path.abspath(p) for p in allowed),
    )
    try:
        yield
    finally:
        _watch.current = previous
