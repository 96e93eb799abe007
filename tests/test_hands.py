"""Hands and joint sets as data: named joint lists with limits, subsets of them, the fit's kinematic tree."""

from __future__ import annotations

import numpy as np
import pytest

from graspflow.hand.joint_sets import JointSet, human_limits, joint_set
from graspflow.hand.joints import CONTACTPOSE23, GABICCINI26, ICUB9
from graspflow.hand.limits import LIMITS_DEG
from graspflow.hand.model import HandModel, human_tree
from graspflow.io.layouts import load_layout


def test_the_papers_joint_sets_carry_seed_001s_limits():
    human = joint_set("gabiccini26")
    assert human.joints == GABICCINI26 and len(joint_set("contactpose23")) == 23
    lower, upper = human.limits(["index_dip_flex", "thumb_mcp_abd"])
    assert np.allclose(np.rad2deg(lower), [0.0, -15.0]) and np.allclose(np.rad2deg(upper), [110.0, 15.0])
    sub = joint_set("contactpose23")
    assert sub.joints == CONTACTPOSE23
    assert np.allclose(np.rad2deg(sub.upper), [LIMITS_DEG[j][1] for j in CONTACTPOSE23])


def test_a_glove_subset_keeps_its_order_and_limits_and_names_a_missing_joint():
    glove = joint_set("gabiccini26").subset(["little_pip_flex", "thumb_cmc_abd"], "glove2")
    assert glove.joints == ("little_pip_flex", "thumb_cmc_abd") and np.allclose(np.rad2deg(glove.upper), [90, 90])
    assert "thumb_cmc_abd" in glove and "wrist_flex" not in glove
    with pytest.raises(ValueError, match="joint set glove2 has no joint 'wrist_flex'"):
        glove.limits(["wrist_flex"])
    with pytest.raises(ValueError, match="lower limit exceeds"):
        JointSet("bad", ("a",), np.array([1.0]), np.array([0.0]))


def test_a_joint_without_a_stated_range_is_unbounded_not_zero():
    icub = joint_set("icub9")
    assert icub.joints == ICUB9 and np.all(np.isneginf(icub.lower)) and np.all(np.isposinf(icub.upper))
    robot = JointSet.from_limits("two_finger", ["a", "b"], {"a": (0.0, 1.5)})
    assert robot.limits(["b", "a"])[1].tolist() == [np.inf, 1.5]


def test_the_fit_tree_bounds_are_the_joint_set_limits_with_a_free_root_pose():
    tree = human_tree()
    lower, upper = tree.bounds()
    assert len(tree) == 32 and tree.joints[:6] == tree.root_joints
    assert np.all(np.isinf(lower[:6])) and np.all(np.isinf(upper[:6]))
    k = tree.index(GABICCINI26)
    assert np.array_equal(lower[k], human_limits(GABICCINI26)[0])
    free = tree.free_except(("wrist_flex", "wrist_dev"))
    assert len(free) == 30 and not set(tree.index(["wrist_flex", "wrist_dev"])) & set(free)
    model = HandModel.create(load_layout("lab27")[0])
    assert model.tree is tree and model.joint_names == tree.joints
