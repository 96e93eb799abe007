"""The robot hands: how well each retargeting method reproduces the human fingertips, and the grasp types
each hand was given."""

from __future__ import annotations

from graspflow.report.model import Section
from graspflow.report.sections.common import SectionInputs, describe_run
from graspflow.report.tables import Column, artifact_table

TITLE = "Robot hands: postures, synergies and grasp types retargeted"
METHOD = "Retargeting by joint table, fingertip positions and DexPilot vectors"
PAPER = [
    "The eigenspaces paper (Sec. 4) proposes eigenspaces as grasp programs for robot hands, the contactpose paper "
    "drives the RBO Hand 3 "
    "by normalised angles and the kinaesthetic paper the iCub by its learned policy. graspflow maps the fitted "
    "human postures, "
    "synergies, policies and named eigenspaces onto the Shadow, Allegro and LEAP hands (MuJoCo Menagerie), an "
    "iCub hand and an RBO Hand 3 approximation, by each hand's joint table, by fingertip positions (damped least "
    "squares) and by wrist-to-tip vectors with a pinch term (DexPilot). The papers give no retargeting errors.",
]
# the tables this section reads (the report stage declares them as its inputs)
TABLES = {"map": ("retarget_errors", "robot_grasp_types")}


def build(inputs: SectionInputs) -> Section:
    section = Section("robots", TITLE, METHOD, PAPER, paper_heading="What the papers propose")
    artifacts = inputs.artifacts
    section.ran.append(
        "The map stage retargeted the fit's final postures (and the ContactPose keypoints, both hands, left ones "
        "mirrored) onto every configured hand with every configured method; human fingertips are the ends of the "
        "fitted model's distal segments in the palm frame, scaled by each hand's fixed middle-finger ratio."
    )
    if describe_run(section, inputs, {"map": TABLES["map"]}):
        section.tables.append(
            artifact_table(
                artifacts,
                "map",
                "retarget_errors",
                ["source", "hand", "method"],
                [
                    Column("postures", "postures", 0),
                    Column("scale", "scale", 3),
                    Column("tip_error_median_m", "tip error median (mm)", 1, 1000),
                    Column("tip_error_p95_m", "tip error 95th pct. (mm)", 1, 1000),
                    Column("precision_kept", "pinches kept (%)", 0, 100),
                    Column("self_penetration_max_m", "self-penetration max (mm)", 1, 1000),
                ],
                "Fingertip error of each hand and method against the scaled human fingertips",
            )
        )
        section.tables.append(
            artifact_table(
                artifacts,
                "map",
                "robot_grasp_types",
                ["subject", "eigenspace", "taxonomy_label"],
                [Column("hand", "hands given it", 0, reduce="nunique")],
                "Robot grasp types: each named eigenspace's mean posture, retargeted onto every hand",
                key_headers=["subject", "eigenspace", "named"],
            )
        )
        section.figures += artifacts.figures(
            "map",
            {
                "figures/tip_errors.png": "Fingertip errors per hand and method",
                "figures/human_beside_robot.png": "The fitted human hand beside each robot hand",
                "renders/human_beside_robot.png": "Rendered by MuJoCo: ten grasps, human beside robot",
            },
        )
    section.discussion.append(
        "Joint tables copy angles and so inherit every difference of link length and joint placement as fingertip "
        "error; the position method reaches the human tips wherever a hand's workspace allows, and the vector "
        "method trades a few millimetres for keeping pinches closed. Four-fingered hands (Allegro, LEAP) and the "
        "coupled iCub and RBO Hand 3 cannot follow the little finger or independent distal joints."
    )
    return section
