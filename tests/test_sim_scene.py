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


def _lowest_point(model, data, geom: int) -> float:
    """The lowest point's height of a mesh, capsule, cylinder, sphere or box geom, from its pose and size."""
    rotation, centre, size = data.geom_xmat[geom].reshape(3, 3), data.geom_xpos[geom], model.geom_size[geom]
    kind = model.geom_type[geom]
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = model.geom_dataid[geom]
        first, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        return float((model.mesh_vert[first : first + count] @ rotation.T + centre)[:, 2].min())
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return float(centre[2] - abs(rotation[2, 2]) * size[1] - size[0])
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:  # the rim's lowest point: the axis tilted by acos(|r_zz|)
        return float(centre[2] - abs(rotation[2, 2]) * size[1] - size[0] * np.sqrt(1.0 - rotation[2, 2] ** 2))
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return float(centre[2] - size[0])
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return float(centre[2] - np.abs(rotation[2]) @ size)
    raise AssertionError(f"geom type {kind} not covered")


@pytest.mark.parametrize(
    ("hand_name", "object_name"), [("rbo3", "wooden_block"), ("icub", "cd_case"), ("shadow", "cuboid")]
)
def test_a_hand_through_the_table_overlaps_it_by_its_full_depth(hand_name, object_name, menagerie_root):
    """Thumb down, these hands reach 3-10 cm below the table top (the Shadow's distal thumb mesh 5.4 cm at
    the cuboid). The start's table overlap (``mj_geomDistance``) is the deepest geom's depth below the
    top, computed from the geoms' poses alone, however far below a slab's underside that would be: the
    table is a half-space. So the start turns thumb up, where the hand overlaps the table less."""
    from graspflow.sim.scene import TABLE_TOP_Z, deepest_overlap
    from graspflow.sim.trial import TrialSettings, _clear_start, _place_hand, _turned

    hand = load_hand(hand_name, menagerie_root=menagerie_root)
    obj = CATALOGUE[object_name]
    scene = build_scene(hand, obj, *side_approach(hand, obj))
    model, data = scene.model, mujoco.MjData(scene.model)
    data.qpos[scene.hand_qpos] = hand.rest
    table = scene.obstacles[1]
    depths = {}
    for turn in (0.0, 180.0):
        _place_hand(scene, data, *_turned(scene, turn))
        depths[turn] = TABLE_TOP_Z - min(_lowest_point(model, data, g) for g in scene.hand_geoms)
        np.testing.assert_allclose(deepest_overlap(scene, data, table), depths[turn], atol=2e-4)
    assert depths[180.0] > 0.03 and depths[180.0] > depths[0.0]
    turn = _clear_start(scene, data, TrialSettings(approach_turns_deg=(0.0, 180.0)))[2]
    assert turn == 0.0
