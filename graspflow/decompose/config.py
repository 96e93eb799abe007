"""The ``decompose:`` config section."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, PositiveFloat, PositiveInt

from graspflow.config.executors import Executor, JoblibExecutor
from graspflow.config.types import ResolvedPath, StrictModel
from graspflow.postures.config import JOINTS_HELP, PostureRows
from graspflow.postures.joints import JointChoice

Method = Literal["pca", "ica", "nmf", "nmfsc", "kmeans"]


class PostureSelection(PostureRows):
    source: Literal["auto", "joint_angles", "keypoint_angles"] = Field(
        "auto", description="joint_angles (fit's, or ingest's without a fit stage), or fit's keypoint_angles"
    )
    selection: Literal["final", "movement", "all"] = Field(
        "final",
        description="final posture of each grasp, N frames per grasp movement (the eigenspaces paper), or all frames",
    )


class KeypointPostures(PostureSelection):
    """The contactpose paper's postures: fit's keypoint_angles, decomposed beside the main posture source."""

    source: Literal["keypoint_angles"] = "keypoint_angles"


class TemporalConfig(StrictModel):
    """The kinaesthetic paper on robot demonstrations ingested as joint_angles + tactile."""

    subject: str = Field("icub", description="the subject id of the demonstrations in the ingest tables")
    joints: JointChoice = Field("all", description=JOINTS_HELP)
    contact_threshold: float = Field(10.0, ge=0.0, description="fingertip contact value that counts as touching")
    savgol_order: PositiveInt = 3
    savgol_frame: PositiveInt = 9
    primitives: PositiveInt = Field(3, description="primitives of the merged preshaping policy")
    clusters: PositiveInt | None = Field(
        7, description="K-Means milestones (the kinaesthetic paper: 7); null: from the longest"
    )
    policy_samples: PositiveInt = 100


class MultimodalConfig(StrictModel):
    """The multimodal paper on a multimodal table (the lab's cups, or a file of the same columns)."""

    path: ResolvedPath
    methods: list[Literal["kmeans", "pca", "nmf", "nmfsc"]] = Field(["kmeans", "pca", "nmf", "nmfsc"])
    components: list[PositiveInt | Literal["all"]] = Field([50, 100, 150, 200, 250, "all"])
    predict_components: list[PositiveInt] = Field([150, 250], description="Table 2 is computed for these")
    max_iter: PositiveInt = Field(2000, description="NMF and NMF-SC: at most this many iterations per size")
    tol: float = Field(
        1e-4, gt=0.0, description="NMF and NMF-SC stop once an iteration lowers the objective by < tol of its start"
    )
    sparseness: float = Field(0.7, ge=0.0, lt=1.0, description="NMF-SC: Hoyer sparseness of the encodings")
    weights: Literal["balanced"] | dict[str, PositiveFloat] = "balanced"


class DecomposeConfig(StrictModel):
    methods: list[Method] = Field(
        ["pca", "ica", "nmf", "nmfsc", "kmeans"], description="decompositions of joint angles"
    )
    components: PositiveInt = Field(5, description="components per method on joint angles")
    nmfsc_sparseness: float = Field(0.5, ge=0.0, lt=1.0, description="Hoyer sparseness of NMF-SC synergies")
    postures: PostureSelection = PostureSelection()
    keypoints: KeypointPostures | None = Field(
        None,
        description="a second decomposition, of fit's keypoint_angles (the contactpose paper), as keypoint_synergies "
        "and keypoint_pca_variance",
    )
    temporal: TemporalConfig | None = None
    multimodal: MultimodalConfig | None = None
    executor: Executor = Field(JoblibExecutor(), description="where the multimodal sweep's methods run (one job each)")
