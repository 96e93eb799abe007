"""Anatomical joint limits of the human hand, the data behind the ``gabiccini26`` joint set
(:mod:`graspflow.hand.joint_sets`), shared by the lab, the fit and the decompositions.

Sources: the contactpose paper's Table I for the four fingers (MCP abduction -15..15 deg, MCP flexion 0..90,
PIP 0..90, DIP 0..110) and its text for the thumb (CMC flexion and abduction and IP flexion 0..90,
MCP like the fingers). Joints that the contactpose paper does not model take ranges from the hand-biomechanics
literature (wrist flexion/extension and deviation; ring and little CMC flexion that arches the palm;
thumb CMC axial rotation). Sign conventions are in docs/hand_conventions.md.
"""

from __future__ import annotations

import numpy as np

from graspflow.hand.joints import GABICCINI26

_DEG = np.pi / 180.0


def _finger(digit: str) -> dict[str, tuple[float, float]]:
    return {
        f"{digit}_mcp_flex": (0.0, 90.0),
        f"{digit}_mcp_abd": (-15.0, 15.0),
        f"{digit}_pip_flex": (0.0, 90.0),
        f"{digit}_dip_flex": (0.0, 110.0),
    }


LIMITS_DEG: dict[str, tuple[float, float]] = {
    "wrist_flex": (-70.0, 80.0),  # extension negative
    "wrist_dev": (-20.0, 35.0),  # radial negative, ulnar positive
    "thumb_cmc_flex": (0.0, 90.0),
    "thumb_cmc_abd": (0.0, 90.0),
    "thumb_cmc_rot": (-20.0, 60.0),  # axial rotation (pronation positive), not in the contactpose paper
    "thumb_mcp_flex": (0.0, 90.0),
    "thumb_mcp_abd": (-15.0, 15.0),
    "thumb_ip_flex": (0.0, 90.0),
    **_finger("index"),
    **_finger("middle"),
    "ring_cmc_flex": (0.0, 25.0),
    **_finger("ring"),
    "little_cmc_flex": (0.0, 35.0),
    **_finger("little"),
}
assert set(LIMITS_DEG) == set(GABICCINI26)

LIMITS_RAD: dict[str, tuple[float, float]] = {k: (lo * _DEG, hi * _DEG) for k, (lo, hi) in LIMITS_DEG.items()}
