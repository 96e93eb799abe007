"""The environment block: software versions, the machine, and each stage's wall time."""

from __future__ import annotations

import os
import platform
import sys
from collections.abc import Sequence
from importlib import metadata

from graspflow.report.artifacts import RunArtifacts
from graspflow.report.model import Cell, ReportTable

PACKAGES = ("graspflow", "numpy", "scipy", "scikit-learn", "pandas", "pyarrow", "mujoco", "filterpy", "matplotlib")


def versions() -> list[tuple[str, str]]:
    found = [("python", platform.python_version())]
    for name in PACKAGES:
        try:
            found.append((name, metadata.version(name)))
        except metadata.PackageNotFoundError:
            found.append((name, "not installed"))
    return found


def environment_table(artifacts: RunArtifacts, stages: Sequence[str]) -> ReportTable:
    """Versions, CPU count and platform, then each stage's wall time from its commit record and the total."""
    rows = [[Cell(name), Cell(version)] for name, version in versions()]
    rows.append([Cell("CPUs"), Cell(str(os.cpu_count()))])
    rows.append([Cell("platform"), Cell(f"{platform.system()} {platform.machine()}, {sys.implementation.name}")])
    total = 0.0
    for stage in stages:
        record = artifacts.record(stage)
        seconds = None if record is None else record.get("wall_s")
        if seconds is None:
            rows.append([Cell(f"{stage} wall time (s)"), Cell("not recorded")])
            continue
        total += seconds
        rows.append([Cell(f"{stage} wall time (s)"), Cell.number(seconds, 1, record=f"{stage}/wall_s")])
    rows.append([Cell("all stages (s)"), Cell.number(total, 1, record="total/wall_s")])
    return ReportTable("Environment and wall times of the stages that made these artifacts", ["", ""], rows)
