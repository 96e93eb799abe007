"""Arrays of joint angles of any rank, their axes named in the config: frames x joints, frames x joints x
subjects, trials x frames x joints, ... and lists of such arrays (MATLAB cell arrays, struct arrays)."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from graspflow.errors import InputError

ARRAY_AXES = ("frame", "joint", "subject", "trial")


@dataclass(frozen=True)
class ArrayTrial:
    """One frames x joints piece of an array, with its position along the subject and trial axes."""

    values: np.ndarray  # (n_frames, n_joints) float64
    subject_index: int | None
    trial_index: int | None


def check_axes(axes: list[str] | tuple[str, ...]) -> None:
    """Axes name each dimension once; frame and joint are required."""
    unknown = [a for a in axes if a not in ARRAY_AXES]
    repeated = sorted({a for a in axes if list(axes).count(a) > 1})
    if unknown or repeated or "frame" not in axes or "joint" not in axes:
        raise ValueError(f"axes {list(axes)}: name each dimension once, from {list(ARRAY_AXES)}, with frame and joint")


def split_array(array: object, axes: list[str] | tuple[str, ...], path: Path, what: str) -> list[ArrayTrial]:
    """The frames x joints pieces of ``array`` whose dimensions are ``axes`` (in order)."""
    values = np.asarray(array)
    if np.iscomplexobj(values) or (not np.issubdtype(values.dtype, np.number) and values.dtype != bool):
        raise InputError(f"{path}: {what} is a {values.dtype} array, expected real numbers")
    if values.ndim == 1 and len(axes) == 2:  # MATLAB squeezes a one-joint (or one-frame) trial
        values = values[:, None] if axes[0] == "frame" else values[None, :]
    if values.ndim != len(axes):
        raise InputError(
            f"{path}: {what} has {values.ndim} dimension(s) {values.shape} but axes names {len(axes)}: {list(axes)}"
        )
    order = [axes.index("frame"), axes.index("joint")] + [axes.index(a) for a in ("subject", "trial") if a in axes]
    values = np.transpose(values.astype(np.float64), order)
    outer = [a for a in ("subject", "trial") if a in axes]
    pieces = []
    for index in itertools.product(*(range(n) for n in values.shape[2:])):
        at = dict(zip(outer, index, strict=True))
        pieces.append(ArrayTrial(values[(slice(None), slice(None), *index)], at.get("subject"), at.get("trial")))
    return pieces


def split_trials(content: object, axes, path: Path, what: str) -> list[ArrayTrial]:
    """An array, or a list of arrays (one per trial: a cell array, a struct array's field)."""
    if isinstance(content, list | tuple):
        pieces = []
        for k, element in enumerate(content):
            for piece in split_array(element, axes, path, f"{what}[{k}]"):
                trial = k if piece.trial_index is None else piece.trial_index
                pieces.append(ArrayTrial(piece.values, piece.subject_index, trial))
        if not pieces:
            raise InputError(f"{path}: {what} is an empty list of trials")
        return pieces
    if isinstance(content, dict):
        raise InputError(
            f"{path}: {what} is a struct with fields {', '.join(sorted(content))}",
            hint="name the field that holds the angles with 'field'",
        )
    return split_array(content, axes, path, what)
