"""What every section builder gets, and the parts they share."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from graspflow.report.artifacts import RunArtifacts
from graspflow.report.model import Section
from graspflow.report.tables import comparison_table
from graspflow.report.values import PaperEntry


@dataclass(frozen=True)
class SectionInputs:
    """The run's artifacts, the paper values, and each configured stage's config section as YAML."""

    artifacts: RunArtifacts
    paper: Mapping[str, PaperEntry]
    config: Mapping[str, str]  # stage -> YAML text; absent when the stage is not configured
    real: RunArtifacts | None = None  # the real recordings' run, when the report names one


def describe_run(section: Section, inputs: SectionInputs, uses: Mapping[str, Sequence[str]]) -> bool:
    """Fill the section's config blocks and artifact list from the tables it ``uses`` (stage -> tables);
    record what is missing. True when every table is there."""
    artifacts = inputs.artifacts
    complete = True
    for stage, tables in uses.items():
        if stage in inputs.config:
            section.config[stage] = inputs.config[stage]
        elif stage not in artifacts.folders or artifacts.record(stage) is None:
            section.missing.append(f"the config has no '{stage}:' section and no {stage} artifacts exist")
            complete = False
            continue
        section.artifacts += artifacts.tables_used(stage, *tables)
        lines = artifacts.missing(stage, *tables)
        section.missing += lines
        complete = complete and not lines
    return complete


def add_comparisons(section: Section, inputs: SectionInputs, *entry_ids: str) -> None:
    for entry_id in entry_ids:
        section.tables.append(comparison_table(inputs.paper[entry_id], inputs.artifacts))
