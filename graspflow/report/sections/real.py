"""The real recordings beside the project (a Qualisys hand, ContactPose grasps, the iCub Grasp Dataset),
when a run of them exists."""

from __future__ import annotations

from graspflow.report.model import Cell, ReportTable, Section
from graspflow.report.sections.common import SectionInputs
from graspflow.report.sections.kinaesthetic import rmse_by_primitives
from graspflow.report.tables import comparison_table
from graspflow.report.values import Ref

TITLE = "Real recordings"
METHOD = "The same stages on recordings from real labs"
PAPER = [
    "The virtual lab is a test bed; these are real recordings kept beside the project: a Qualisys marker "
    "recording of a hand, ContactPose grasps (keypoints of both hands) and the iCub Grasp Dataset's "
    "kinaesthetic demonstrations. There is no ground truth for their angles: the figures are fit residuals and "
    "the temporal synergies' reconstruction error, beside the kinaesthetic paper's values.",
]
# the real run's tables this section reads (the report stage declares them as its inputs)
TABLES = {"fit": ("residuals", "keypoint_residuals"), "decompose": ("temporal_rmse",)}
NOT_MARKERS = ("subject", "session", "trial", "frame", "time_s", "hand")


def build(inputs: SectionInputs) -> Section:
    section = Section("real", TITLE, METHOD, PAPER, label="real recordings", run="real", paper_heading="The recordings")
    real = inputs.real
    if real is None or all(real.record(stage) is None for stage in ("ingest", "fit", "decompose")):
        section.missing.append(
            "no run of the real recordings: with the shared data beside the project, run "
            "graspflow run configs/real_recordings.yaml (make reproduce-paper does when it finds them)"
        )
        return section
    section.ran.append(
        "configs/real_recordings.yaml ingested the three recordings, fitted the Qualisys hand (its own marker "
        "layout, looser offset priors) and the ContactPose keypoints, and decomposed the iCub demonstrations."
    )
    for stage, tables in TABLES.items():
        section.artifacts += real.tables_used(stage, *tables)
        section.missing += real.missing(stage, *tables)
    if real.has("fit", "residuals"):
        section.tables.append(_rms_table(real, "residuals", "Qualisys hand: marker residuals, RMS over frames (mm)"))
    if real.has("fit", "keypoint_residuals"):
        section.tables.append(
            _rms_table(real, "keypoint_residuals", "ContactPose hands: keypoint residuals, RMS over grasps (mm)")
        )
    if real.has("decompose", "temporal_rmse"):
        section.tables.append(comparison_table(inputs.paper["kinaesthetic_rmse"], real))
        section.tables.append(
            rmse_by_primitives(real, "iCub Grasp Dataset: reconstruction error of the demonstrations")
        )
    section.discussion.append(
        "Residuals measure how well the fitted model explains the markers or keypoints, not how right its angles "
        "are; on real hands they include marker placement that no protocol documents. The iCub Grasp Dataset "
        "holds demonstrations on the robot of the kinaesthetic paper, the iCub, with objects of its own, so its errors "
        "are of "
        "the paper's kind though not of its trials."
    )
    return section


def _rms_table(real, table: str, caption: str) -> ReportTable:
    frame = real.table("fit", table)
    rows = []
    for column in (c for c in frame.columns if c not in NOT_MARKERS):
        ref = Ref("fit", table, column, {}, "rms", 1000.0)
        rows.append([Cell(column.replace("_", " ")), Cell.number(real.value(ref), 2, ref=ref)])
    return ReportTable(caption, ["point", "RMS (mm)"], rows, collapsed=True)
