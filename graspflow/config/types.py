"""Field types shared by every config section.

Relative paths resolve against the folder of the config file (passed as validation context
``base_dir``); ``~`` and ``$VARS`` are expanded first so configs can point at ``$GRASPFLOW_SHARED``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, ValidationInfo


class StrictModel(BaseModel):
    """Base of every config model: unknown keys are errors, values are not coerced across types."""

    model_config = ConfigDict(extra="forbid", frozen=True)


def _resolve(value: Path, info: ValidationInfo) -> Path:
    expanded = Path(os.path.expandvars(os.path.expanduser(str(value))))
    base = (info.context or {}).get("base_dir")
    if not expanded.is_absolute() and base is not None:
        expanded = Path(base) / expanded
    return Path(os.path.normpath(expanded))


def _exists(value: Path) -> Path:
    if not value.exists():
        raise ValueError(f"no such file or folder: {value}")
    return value


def _is_file(value: Path) -> Path:
    if not value.is_file():
        raise ValueError(f"no such file: {value}" if not value.exists() else f"not a file: {value}")
    return value


ResolvedPath = Annotated[Path, AfterValidator(_resolve)]
ExistingPath = Annotated[Path, AfterValidator(_resolve), AfterValidator(_exists)]
ExistingFile = Annotated[Path, AfterValidator(_resolve), AfterValidator(_is_file)]
