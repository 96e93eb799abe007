"""A scene built at another approach differs only in the pose and in what MuJoCo derives from it."""

from __future__ import annotations

import mujoco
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


def _slab_depth(model, data, geom: int, top: float, thickness: float) -> float:
    """How far a capsule must move up or down to leave the horizontal slab between ``top - thickness`` and
    ``top`` (0 when it is out of it), from its pose and size alone: a slab as wide as the table, whose
    sides are farther than either."""
    radius, half_length = model.geom_size[geom, :2]
    reach = abs(data.geom_xmat[geom].reshape(3, 3)[2, 2]) * half_length  # the axis's vertical extent
    centre = data.geom_xpos[geom][2]
    up = top - (centre - reach - radius)
    down = (centre + reach + radius) - (top - thickness)
    return max(0.0, min(up, down))


@pytest.mark.parametrize(("hand_name", "object_name"), [("rbo3", "wooden_block"), ("icub", "cd_case")])
def test_a_capsule_through_the_table_overlaps_it_by_its_full_depth(hand_name, object_name, menagerie_root):
    """Thumb down, these hands' thumb capsules pierce the 4 cm table. The start's table overlap
    (``mj_geomDistance``) is at least each capsule's depth in the slab, computed from the geoms' poses
    alone, so the start turns thumb up, where the hand overlaps the table less."""
    from graspflow.sim.scene import TABLE_TOP_Z, deepest_overlap
    from graspflow.sim.trial import TrialSettings, _clear_start, _place_hand, _turned

    hand = load_hand(hand_name, menagerie_root=menagerie_root)
    obj = CATALOGUE[object_name]
    scene = build_scene(hand, obj, *side_approach(hand, obj))
    model, data = scene.model, mujoco.MjData(scene.model)
    data.qpos[scene.hand_qpos] = hand.rest
    table = scene.obstacles[1]
    thickness = 2 * model.geom_size[table, 2]
    capsules = [g for g in scene.hand_geoms if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE]
    depths = {}
    for turn in (0.0, 180.0):
        _place_hand(scene, data, *_turned(scene, turn))
        depths[turn] = max(_slab_depth(model, data, g, TABLE_TOP_Z, thickness) for g in capsules)
        assert deepest_overlap(scene, data, table) >= depths[turn] - 1e-6
    assert depths[180.0] > 0.03 and depths[180.0] > depths[0.0]
    turn = _clear_start(scene, data, TrialSettings(approach_turns_deg=(0.0, 180.0)))[2]
    assert turn == 0.0
