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


# A path only: whether it exists is the runner's question, through the stage's declared inputs, when the run
# starts (a file the lab stage will write does not exist while the config loads).
ResolvedPath = Annotated[Path, AfterValidator(_resolve)]
