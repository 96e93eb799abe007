"""One exception family for user errors.

A :class:`GraspflowError` is something the user can fix (a config key, a file, a unit). The CLI
prints it as one line, with its hint if it has one, and exits with status 2. Anything else is a bug
and keeps its traceback.
"""

from __future__ import annotations


class GraspflowError(Exception):
    """A user error: one line that names the file and the problem, plus an optional hint."""

    def __init__(self, message: str, *, hint: str | None = None):
        super().__init__(message)
        self.message = message
        self.hint = hint

    def one_line(self) -> str:
        text = " ".join(self.message.split())
        if self.hint:
            text += f" (hint: {' '.join(self.hint.split())})"
        return text


class ConfigError(GraspflowError):
    """The YAML config is malformed, has an unknown key, a wrong type or names a missing file."""


class InputError(GraspflowError):
    """A recording or table cannot be read, or its content is implausible."""


class ArtifactError(GraspflowError):
    """An artifact cannot be written or read (permissions, corruption, missing upstream stage)."""


class StageNotBuiltError(GraspflowError):
    """The stage exists in the design but is not implemented in this version."""


class DataError(InputError, ValueError):
    """Data an estimator cannot work on (no spread, too few samples): a user error, and a ValueError to
    scikit-learn's conventions, so that estimators keep their contract while the CLI prints one line."""
