"""The ``report:`` config section."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from graspflow.config.types import ResolvedPath, StrictModel

SectionName = Literal["eigenspaces", "contactpose", "kinaesthetic", "multimodal", "robots", "real"]


class ReportConfig(StrictModel):
    title: str = "graspflow: the four papers' experiments, run end to end"
    sections: list[SectionName] = Field(
        ["eigenspaces", "contactpose", "kinaesthetic", "multimodal", "robots", "real"],
        description="eigenspaces, contactpose, kinaesthetic, multimodal: one per paper; robots: the retargeting; "
        "real: the real recordings' run",
    )
    real_recordings: ResolvedPath | None = Field(
        None, description="run folder of configs/real_recordings.yaml (its ingest, fit and decompose folders)"
    )
    paper_values: ResolvedPath | None = Field(None, description="a paper-values YAML instead of graspflow's own")
