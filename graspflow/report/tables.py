"""Report tables built from artifact values: paper beside ours, and artifact rows as they are."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from graspflow.report.artifacts import RunArtifacts
from graspflow.report.model import Cell, ReportTable
from graspflow.report.values import PaperEntry, Ref


def relative_difference(ours: float, paper: float) -> float:
    """(ours - paper) / |paper| in percent; NaN when the paper's value is 0."""
    return 100.0 * (ours - paper) / abs(paper) if paper != 0 else float("nan")


def comparison_table(entry: PaperEntry, artifacts: RunArtifacts, collapse_over: int = 14) -> ReportTable:
    """A paper entry's numbers beside graspflow's: paper, ours, ours - paper, and the relative difference."""
    unit = f" ({entry.unit})" if entry.unit else ""
    rows = []
    for item in entry.values:
        ours = artifacts.value(item.ours)
        rows.append(
            [
                Cell(item.label),
                Cell.number(item.value, entry.decimals, paper=item.id),
                Cell.number(ours, entry.decimals, ref=item.ours),
                Cell.number(ours - item.value, entry.decimals, paper=item.id, ref=item.ours, diff="abs"),
                Cell.number(relative_difference(ours, item.value), 0, paper=item.id, ref=item.ours, diff="rel"),
            ]
        )
    return ReportTable(
        caption=f"{entry.quantity}{unit}: the paper's {entry.location} beside graspflow",
        header=["", "paper", "graspflow", "graspflow - paper", "relative (%)"],
        rows=rows,
        collapsed=len(rows) > collapse_over,
    )


@dataclass(frozen=True)
class Column:
    """A printed column of an artifact: its name, header, decimals and scale into the printed unit."""

    name: str
    header: str
    decimals: int = 2
    scale: float = 1.0
    reduce: str = "first"
    bound: float | None = None


def artifact_table(
    artifacts: RunArtifacts,
    stage: str,
    table: str,
    keys: Sequence[str],
    columns: Sequence[Column],
    caption: str,
    rows: Sequence[Mapping[str, Any]] | None = None,
    key_headers: Sequence[str] | None = None,
) -> ReportTable | None:
    """One report row per distinct value of ``keys`` (or per given ``rows`` filter), each column reduced
    over that row's artifact rows; None when the table is absent."""
    frame = artifacts.table(stage, table)
    if frame is None:
        return None
    if rows is None:
        distinct = frame[list(keys)].drop_duplicates().itertuples(index=False)
        rows = [dict(zip(keys, values, strict=True)) for values in distinct]
    body = []
    for where in rows:
        cells = [Cell(_text(where.get(key, ""))) for key in keys]
        for column in columns:
            ref = Ref(stage, table, column.name, where, column.reduce, column.scale, column.bound)
            cells.append(Cell.number(artifacts.value(ref), column.decimals, ref=ref))
        body.append(cells)
    header = list(key_headers or keys) + [column.header for column in columns]
    return ReportTable(caption=caption, header=header, rows=body, collapsed=len(body) > 14)


def _text(value: Any) -> str:
    if isinstance(value, float) and math.isfinite(value) and value.is_integer():
        return str(int(value))
    return str(value).replace("_", " ")
