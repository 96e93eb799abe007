"""Which trials and joints become postures: the settings decompose and taxonomy share."""

from __future__ import annotations

from pydantic import Field, PositiveInt

from graspflow.config.types import StrictModel
from graspflow.postures.joints import JointChoice

NOT_GRASPS = ("reference_flat",)  # the lab's (and a typical protocol's) flat-hand reference trial
JOINTS_HELP = "all: every joint recorded in every trial; inner: those without the wrist; or a list of joint names"


class PostureRows(StrictModel):
    """The grasp trials and joints whose postures a section analyses."""

    frames_per_movement: PositiveInt = Field(
        20, description="postures per grasp movement (the eigenspaces paper, section 2)"
    )
    exclude_labels: list[str] = Field(list(NOT_GRASPS), description="trial labels that are not grasps")
    joints: JointChoice = Field("all", description=JOINTS_HELP)
    sources: list[str] | None = Field(None, description="ingest sources whose trials are analysed; default all")
    per_subject: bool = Field(
        False,
        description="one analysis per subject (the eigenspaces paper's taxonomies) instead of one over the "
        "postures of all subjects pooled (the contactpose paper's synergies)",
    )
