"""Build the report from a run's artifacts: one section per paper, the robot hands, the real recordings."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from graspflow.report.artifacts import RunArtifacts
from graspflow.report.html import render_html
from graspflow.report.markdown import render_markdown
from graspflow.report.model import Report
from graspflow.report.sections import contactpose, eigenspaces, kinaesthetic, multimodal, real, robots
from graspflow.report.sections.common import SectionInputs
from graspflow.report.sections.environment import environment_table
from graspflow.report.values import PaperEntry

SECTIONS = {
    "eigenspaces": eigenspaces.build,
    "contactpose": contactpose.build,
    "kinaesthetic": kinaesthetic.build,
    "multimodal": multimodal.build,
    "robots": robots.build,
    "real": real.build,
}
# The tables each section reads, so that the report stage declares them as its inputs.
SECTION_TABLES = {
    "eigenspaces": eigenspaces.TABLES,
    "contactpose": contactpose.TABLES,
    "kinaesthetic": kinaesthetic.TABLES,
    "multimodal": multimodal.TABLES,
    "robots": robots.TABLES,
}
REAL_TABLES = real.TABLES


def build_report(
    *,
    title: str,
    sections: Sequence[str],
    folders: Mapping[str, Path],
    run_dir: Path,
    paper: Mapping[str, PaperEntry],
    config: Mapping[str, str],
    stages: Sequence[str],
    real_folders: Mapping[str, Path] | None = None,
    real_dir: Path | None = None,
) -> Report:
    """The report's content; ``stages`` are the pipeline's stages in order (for the wall times)."""
    artifacts = RunArtifacts(folders, run_dir)
    real_artifacts = RunArtifacts(real_folders, real_dir) if real_folders is not None else None
    inputs = SectionInputs(artifacts, paper, config, real_artifacts)
    built = [SECTIONS[name](inputs) for name in sections]
    return Report(title, built, environment_table(artifacts, [s for s in stages if artifacts.record(s) is not None]))


def report_pages(report: Report) -> dict[str, str]:
    """The report's files (relative path -> text): ``index.html`` and ``summary.md``."""
    return {"index.html": render_html(report), "summary.md": render_markdown(report)}
