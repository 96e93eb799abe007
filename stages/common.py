"""What every stage command shares: progress bars, printing an execution, the error handler, which joint angles a
posture stage reads."""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from graspflow.errors import GraspflowError
from graspflow.pipeline.contract import TableInput
from graspflow.pipeline.runner import Execution

EXIT_USER_ERROR = 2
console = Console(stderr=True, highlight=False, soft_wrap=True)


def progress_bars(quiet: bool) -> Callable[[str, int | None], Callable[[Iterator], Iterator]]:
    """A progress factory: wraps an iterator in a rich bar (silent with --quiet)."""

    def factory(description: str, total: int | None = None) -> Callable[[Iterator], Iterator]:
        def wrap(items: Iterator) -> Iterator:
            if quiet:
                yield from items
                return
            columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
            with Progress(*columns, console=console, transient=True) as bar:
                task = bar.add_task(description, total=total)
                for item in items:
                    yield item
                    bar.advance(task)

        return wrap

    return factory


def reporter(quiet: bool, folders: dict[str, Path]) -> Callable[[Execution], None]:
    """Print what a stage did: its summary and tables (unless quiet), then one status line."""

    def report(execution: Execution) -> None:
        if execution.ran and not quiet:
            for line in execution.summary:
                console.print(f"  {line}", markup=False)
            for table, rows in execution.rows.items():
                console.print(f"  wrote {folders[execution.stage] / table}.parquet ({rows} rows)", markup=False)
        status = f"ran ({execution.reason})" if execution.ran else "up to date"
        console.print(f"{execution.stage}: {status} in {format_seconds(execution.wall_s)}", markup=False)

    return report


def format_seconds(seconds: float) -> str:
    """``4.2 s`` under a minute, else ``3 min 07 s``."""
    if seconds < 60:
        return f"{seconds:.1f} s"
    minutes, rest = divmod(round(seconds), 60)
    return f"{minutes} min {rest:02d} s"


def user_errors(command: Callable) -> Callable:
    """Print a GraspflowError as one line and exit 2; anything else keeps its traceback."""

    @functools.wraps(command)
    def wrapper(*args, **kwargs):
        try:
            return command(*args, **kwargs)
        except GraspflowError as exc:
            console.print(f"error: {exc.one_line()}", markup=False)
            raise typer.Exit(EXIT_USER_ERROR) from None
        except KeyboardInterrupt:
            console.print("interrupted: no artifact of the running stage was replaced", markup=False)
            sys.exit(130)

    return wrapper


def joint_angles_input(config, source: str = "auto"):
    """The joint_angles a posture stage reads: fit's (mocap) or ingest's (glove data, robot logs);
    ``auto`` takes fit's when the config has a fit section."""
    if source == "fit" or (source in ("auto", "joint_angles") and config.fit is not None):
        return TableInput("fit", "joint_angles")
    return TableInput("ingest", "joint_angles")
