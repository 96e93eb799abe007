"""The ingest tables built from what the readers collected: per-frame blocks of each trial, joined into wide
tables (identity columns first, then value columns), and the trials table."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from graspflow.io.artifacts import Column, Table
from graspflow.io.hashing import sha256_file

TRIAL_COLUMNS: dict[str, Column] = {
    "subject": Column("", "subject id"),
    "session": Column("", "recording session"),
    "trial": Column("", "trial number, unique within subject and session"),
    "source": Column("", "name of the config source the trial came from"),
    "kind": Column("", "reader used (ingest source kind)"),
    "object": Column("", "grasped object"),
    "intent": Column("", "task intent (e.g. use, handoff)"),
    "label": Column("", "grasp label if known"),
    "hand": Column("", "hands recorded: left, right or left+right"),
    "repetition": Column("", "repetition number in the source (iCub file name); -1 if none"),
    "start_s": Column("s", "trial start on the recording clock"),
    "end_s": Column("s", "trial end on the recording clock"),
    "n_frames": Column("", "frames in the trial"),
    "rate_hz": Column("Hz", "sampling rate; NaN if the source does not state one"),
    "joints": Column("", "joints its source records, comma-separated (joint-angle sources)"),
    "source_file": Column("", "file the trial was read from"),
    "source_sha256": Column("", "sha256 of that file"),
}


@dataclass
class Block:
    """Rows of one trial for a per-frame table, before the wide table is built."""

    ids: tuple[str, int, int]
    time_s: np.ndarray
    values: dict[str, np.ndarray]
    extra: dict[str, object] = field(default_factory=dict)


class Collector:
    """Trials and per-frame blocks as the readers find them, with the sha256 of every file read."""

    def __init__(self) -> None:
        self.blocks: dict[str, list[Block]] = defaultdict(list)
        self.trials: list[dict[str, object]] = []
        self.inputs: dict[str, str] = {}
        self.joint_sets: dict[str, list[str]] = {}  # joint-angle source -> the joints it records
        self._next_trial: dict[tuple[str, int], int] = defaultdict(int)

    def new_trial(self, subject: str, session: int) -> int:
        self._next_trial[(subject, session)] += 1
        return self._next_trial[(subject, session)]

    def file_hash(self, path: Path) -> str:
        key = str(path)
        if key not in self.inputs:
            self.inputs[key] = sha256_file(path)
        return self.inputs[key]

    def add_trial(self, source, kind, path, subject, session, trial, **facts) -> None:
        row = {
            "subject": subject,
            "session": session,
            "trial": trial,
            "source": source,
            "kind": kind,
            "object": None,
            "intent": None,
            "label": None,
            "hand": None,
            "repetition": -1,
            "start_s": np.nan,
            "end_s": np.nan,
            "n_frames": 0,
            "rate_hz": np.nan,
            "joints": None,
            "source_file": str(path),
            "source_sha256": self.file_hash(path),
        }
        row.update({k: v for k, v in facts.items() if v is not None})
        self.trials.append(row)


_VALUE_UNITS = {
    "markers": ("m", "marker position in the lab frame", np.float32),
    "keypoints": ("m", "hand keypoint position (OpenPose 21 layout)", np.float32),
    "joint_angles": ("rad", "joint angle", np.float64),
    "tactile": ("", "fingertip tactile reading (raw sensor units, 255 = no pressure)", np.float64),
}


def assemble(collector: Collector) -> dict[str, Table]:
    tables: dict[str, Table] = {}
    for table_name, blocks in collector.blocks.items():
        unit, meaning, dtype = _VALUE_UNITS[table_name]
        value_columns = list(dict.fromkeys(c for b in blocks for c in b.values))
        extra_columns = list(dict.fromkeys(c for b in blocks for c in b.extra))
        sizes = [len(b.time_s) for b in blocks]
        total = int(sum(sizes))
        data: dict[str, np.ndarray] = {
            "subject": np.repeat(np.array([b.ids[0] for b in blocks], dtype=object), sizes),
            "session": np.repeat(np.array([b.ids[1] for b in blocks], dtype=np.int64), sizes),
            "trial": np.repeat(np.array([b.ids[2] for b in blocks], dtype=np.int64), sizes),
            "frame": np.concatenate([np.arange(n, dtype=np.int64) for n in sizes]),
        }
        for column in extra_columns:
            data[column] = np.repeat(np.array([b.extra.get(column) for b in blocks], dtype=object), sizes)
        data["time_s"] = np.concatenate([b.time_s for b in blocks]).astype(np.float64)
        for column in value_columns:
            filled = np.full(total, np.nan, dtype=dtype)
            offset = 0
            for block, n in zip(blocks, sizes, strict=True):
                if column in block.values:
                    filled[offset : offset + n] = block.values[column]
                offset += n
            data[column] = filled
        frame = pd.DataFrame(data)
        for column in extra_columns:
            if all(isinstance(v, float) for v in frame[column]):
                frame[column] = frame[column].astype(np.float64)
        columns = {
            "subject": Column("", "subject id"),
            "session": Column("", "recording session"),
            "trial": Column("", "trial number"),
            "frame": Column("", "frame index within the trial"),
            "time_s": Column("s", "time on the recording clock (NaN if the source has none)"),
        }
        if "hand" in extra_columns:
            columns["hand"] = Column("", "left or right hand")
        if "moving" in extra_columns:
            columns["moving"] = Column("", "1 if this hand moved the object (ContactPose), NaN if unknown")
        columns.update({c: Column(unit, meaning) for c in value_columns})
        extra = {"joint_sets": collector.joint_sets} if table_name == "joint_angles" else {}
        tables[table_name] = Table(frame, columns, extra=extra)
    trials = pd.DataFrame(collector.trials, columns=list(TRIAL_COLUMNS))
    trials = trials.astype(
        {
            "object": "string",
            "intent": "string",
            "label": "string",
            "hand": "string",
            "joints": "string",
            "session": np.int64,
            "trial": np.int64,
            "repetition": np.int64,
            "n_frames": np.int64,
            "start_s": np.float64,
            "end_s": np.float64,
            "rate_hz": np.float64,
        }
    )
    tables["trials"] = Table(trials, TRIAL_COLUMNS)
    return tables
