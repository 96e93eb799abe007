"""A scene built at another approach differs only in the pose and in what MuJoCo derives from it."""

from __future__ import annotations

import numpy as np
import pytest

from graspflow.robot.hand import load_hand
from graspflow.sim.objects import CATALOGUE
from graspflow.sim.scene import approach_pose, build_scene, side_approach

# The hand target's and base's pose, and the constants MuJoCo computes at qpos0 (mj_setConst).
POSE_AND_DERIVED = {
    "body_pos", "body_quat", "qpos0", "qpos_spring",
    "actuator_acc0", "body_invweight0", "dof_M0", "dof_invweight0", "dof_length", "tendon_invweight0",
    "light_poscom0",
}  # fmt: skip


def _differences(first, second) -> set[str]:
    names = set()
    for name in dir(first):
        a = getattr(first, name)
        if name.startswith("_") or not isinstance(a, np.ndarray) or a.dtype == object:
            continue
        if not np.array_equal(a, getattr(second, name), equal_nan=True):
            names.add(name)
    return names


@pytest.mark.parametrize("hand_name", ["icub", "rbo3", "allegro"])
def test_only_the_pose_differs_between_approaches(hand_name, menagerie_root):
    hand = load_hand(hand_name, menagerie_root=menagerie_root)
    cylinder = CATALOGUE["cylinder"]
    side = build_scene(hand, cylinder, *side_approach(hand, cylinder))
    top = build_scene(hand, cylinder, *approach_pose(hand, cylinder, 0.02, "top"))
    differences = _differences(side.model, top.model)
    assert {"body_pos", "qpos0"} <= differences <= POSE_AND_DERIVED, differences - POSE_AND_DERIVED
    for scene in (side, top):  # the base's mass sits at its frame's origin, whatever the approach
        np.testing.assert_array_equal(scene.model.body_ipos[scene.hand_base], 0.0)
        np.testing.assert_array_equal(scene.model.body_iquat[scene.hand_base], [1.0, 0.0, 0.0, 0.0])
