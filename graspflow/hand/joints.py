"""Joint and keypoint names that every stage and table shares.

Joint names follow ``<digit>_<joint>_<motion>`` (docs/joints.md lists every set).
"""

from __future__ import annotations

# gabiccini26 (the eigenspaces paper, section 2): 2 wrist + 24 inner-hand DoFs.
WRIST_JOINTS: tuple[str, ...] = ("wrist_flex", "wrist_dev")
THUMB_JOINTS: tuple[str, ...] = (
    "thumb_cmc_flex",
    "thumb_cmc_abd",
    "thumb_cmc_rot",
    "thumb_mcp_flex",
    "thumb_mcp_abd",
    "thumb_ip_flex",
)


def _long_finger(digit: str) -> tuple[str, ...]:
    return (f"{digit}_mcp_flex", f"{digit}_mcp_abd", f"{digit}_pip_flex", f"{digit}_dip_flex")


INNER_HAND_JOINTS: tuple[str, ...] = (
    THUMB_JOINTS
    + _long_finger("index")
    + _long_finger("middle")
    + ("ring_cmc_flex",)
    + _long_finger("ring")
    + ("little_cmc_flex",)
    + _long_finger("little")
)
GABICCINI26: tuple[str, ...] = WRIST_JOINTS + INNER_HAND_JOINTS

# contactpose23 (the contactpose paper): the 26 above without the wrist and without the thumb CMC rotation.
CONTACTPOSE23: tuple[str, ...] = tuple(j for j in INNER_HAND_JOINTS if j != "thumb_cmc_rot")

# The 9 encoders of the iCub hand (joints 7-15 of the arm chain, the kinaesthetic paper's section II and the
# iCub Grasp Dataset README), in file order. Distal encoders drive coupled PIP+DIP (+IP) tendons and
# the last one drives ring and little finger together.
ICUB9: tuple[str, ...] = (
    "fingers_mcp_abd",  # 7  hand_finger: adduction/abduction of index, ring and little
    "thumb_cmc_opp",  # 8  thumb_oppose
    "thumb_mcp_flex",  # 9  thumb_proximal
    "thumb_ip_flex",  # 10 thumb_distal (coupled)
    "index_mcp_flex",  # 11 index_proximal
    "index_pip_flex",  # 12 index_distal (PIP+DIP coupled)
    "middle_mcp_flex",  # 13 middle_proximal
    "middle_pip_flex",  # 14 middle_distal (PIP+DIP coupled)
    "ringlittle_all_flex",  # 15 pinky: ring and little, all joints coupled
)

ICUB_FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")
ICUB_TAXELS_PER_FINGERTIP = 12

# OpenPose / ContactPose 21 hand keypoints, in file order: wrist, then 4 per digit from base to tip.
DIGITS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")
OPENPOSE21: tuple[str, ...] = ("wrist", *(f"{d}_{k}" for d in DIGITS for k in (1, 2, 3, 4)))

JOINT_SETS: dict[str, tuple[str, ...]] = {
    "gabiccini26": GABICCINI26,
    "contactpose23": CONTACTPOSE23,
    "icub9": ICUB9,
}

assert len(GABICCINI26) == 26 and len(CONTACTPOSE23) == 23 and len(OPENPOSE21) == 21


def all_known_joints() -> tuple[str, ...]:
    """Every joint name graspflow knows, in a stable order without repeats."""
    seen: dict[str, None] = {}
    for names in JOINT_SETS.values():
        seen.update(dict.fromkeys(names))
    return tuple(seen)
