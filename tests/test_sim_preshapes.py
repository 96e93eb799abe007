"""Grasp trials' preshapes from map's tables, per-object approaches, and enveloping by pressure inputs."""

from __future__ import annotations

import mujoco
import numpy as np
import pandas as pd
import pytest

from graspflow.errors import InputError
from graspflow.robot.hand import load_hand
from graspflow.sim.envelope import EnvelopeSettings, envelope
from graspflow.sim.preshapes import answers_to, grasp_type_preshape, recorded_preshape
from graspflow.sim.scene import ObjectSpec, approach_pose, side_approach

CD_CASE = ObjectSpec("cd_case", "box", (0.071, 0.062, 0.005), 0.08, 0.8)


@pytest.fixture(scope="module")
def rbo3():
    return load_hand("rbo3")


def _table(hand, rows):
    """Map-table rows for ``hand``: each dict's entries plus one value for every joint column."""
    return pd.DataFrame([{**row, **{f"q_{j}": value for j in hand.joints}} for row, value in rows])


def test_labels_answer_to_a_grasp_type_by_name_or_alias():
    assert answers_to("power_sphere", "sphere") and answers_to("sphere", "power_sphere")
    assert answers_to("Medium wrap", "medium_wrap") and answers_to("thumb-4-finger", "thumb_4_finger")
    assert not answers_to("tripod", "medium_wrap") and not answers_to("precision_sphere", "sphere")


def test_a_grasp_type_preshape_averages_the_subjects_eigenspace_means(rbo3):
    base = {"hand": "rbo3", "method": "position", "posture": "mean"}
    table = _table(
        rbo3,
        [
            ({**base, "subject": "S1", "taxonomy_label": "medium_wrap"}, 0.2),
            ({**base, "subject": "S2", "taxonomy_label": "medium_wrap"}, 0.4),
            ({**base, "subject": "S2", "taxonomy_label": "medium_wrap", "posture": "end_max"}, 1.0),
            ({**base, "subject": "S1", "taxonomy_label": "tripod"}, 0.9),
            ({**base, "subject": "S1", "taxonomy_label": "medium_wrap", "method": "joint"}, 0.7),
        ],
    )
    np.testing.assert_allclose(grasp_type_preshape(table, rbo3, "rbo3", "medium_wrap", "position"), 0.3)
    with pytest.raises(InputError, match=r"no position eigenspace named 'lateral_pinch' for rbo3 \(named: medium_wrap"):
        grasp_type_preshape(table, rbo3, "rbo3", "lateral_pinch", "position")


def test_a_recorded_preshape_is_the_medoid_of_the_type_s_grasps(rbo3):
    base = {"hand": "rbo3", "method": "position", "label": "sphere"}
    values = [0.1, 0.2, 0.25, 0.3, 0.9]  # the medoid is 0.25 (the mean, 0.35, is none of them)
    table = _table(rbo3, [(base, v) for v in values] + [({**base, "label": "tripod"}, 0.3)])
    np.testing.assert_allclose(recorded_preshape(table, rbo3, "rbo3", "power_sphere", "position"), 0.25)
    with pytest.raises(InputError, match="no position posture of a 'lateral_pinch' trial for rbo3"):
        recorded_preshape(table, rbo3, "rbo3", "lateral_pinch", "position")


def test_the_top_approach_faces_the_object_from_above_at_the_clearance(rbo3):
    rotation, origin = approach_pose(rbo3, CD_CASE, 0.02, "top")
    np.testing.assert_allclose(-rotation[:, 2], [0.0, 0.0, -1.0])  # palmar down
    palm_centre = origin + rotation @ (np.array([0.07, 0.0, -0.015]) * rbo3.scale)
    # the pose is a command, rounded to a nanometre
    np.testing.assert_allclose(palm_centre, [0.0, 0.0, 2 * CD_CASE.size[2] + 0.02], atol=1e-9)
    side = approach_pose(rbo3, CD_CASE, 0.02, "side", height_m=0.01)
    np.testing.assert_allclose(side[1] - side_approach(rbo3, CD_CASE, 0.02)[1], [0.0, 0.0, 0.01])


def test_a_pressure_input_closes_by_the_pressure_that_bends_its_joints_c_each(rbo3):
    """The RBO Hand 3's finger input bends four segments on springs: one radian of each takes 1/67.5 deg of
    pressure, and its tendon (moment arm 1 cm on each) lengthens 4 cm."""
    ctrl_per_rad, length_per_rad = rbo3.closing_units(["index", "thumb"])
    np.testing.assert_allclose(ctrl_per_rad, 1 / np.deg2rad(67.5), rtol=1e-9)
    np.testing.assert_allclose(length_per_rad, [0.04, 0.03], rtol=1e-9)


def _pressure_joint(wall_deg):
    """A link on a spring hinge (0-120 deg) bent by a force input through a tendon of moment arm 1 cm;
    a post stops it at ``wall_deg``. Input 1 bends the free link 90 deg."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.gravity = [0.0, 0.0, 0.0]
    link = spec.worldbody.add_body(name="link")
    link.add_joint(
        name="hinge",
        type=mujoco.mjtJoint.mjJNT_HINGE,
        axis=[0, 0, 1],
        range=[0, np.deg2rad(120)],
        stiffness=0.05,
        damping=0.004,
    )
    link.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0.01, 0, 0, 0.1, 0, 0], size=[0.01, 0, 0], mass=0.05)
    angle = np.deg2rad(wall_deg) + np.arcsin(0.02 / 0.08)
    spec.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.01, 0.02, 0], pos=[0.08 * np.cos(angle), 0.08 * np.sin(angle), 0]
    )
    tendon = spec.add_tendon(name="tendon")
    tendon.wrap_joint("hinge", 0.01)
    pressure = spec.add_actuator(name="pressure", trntype=mujoco.mjtTrn.mjTRN_TENDON, target="tendon")
    pressure.set_to_motor()
    pressure.gainprm[0] = np.deg2rad(90) * 0.05 / 0.01
    pressure.ctrlrange, pressure.ctrllimited = [0.0, 1.0], mujoco.mjtLimited.mjLIMITED_TRUE
    model = spec.compile()
    return model, mujoco.MjData(model)


def test_a_pressure_finger_stalls_within_one_increment_of_a_block():
    model, data = _pressure_joint(40.0)
    units = np.array([1 / np.deg2rad(90)]), np.array([0.01])
    result = envelope(model, data, np.array([0]), np.array([1.0]), EnvelopeSettings(), *units)
    assert result.success and result.ended_by == "stationary"
    assert abs(np.rad2deg(data.qpos[0]) - 40.0) < EnvelopeSettings().increment_deg
    # read in the tendon's metres, the finger's travel would look a hundred times smaller: stationary at
    # the first horizon, far short of the post
    model, data = _pressure_joint(40.0)
    unscaled = envelope(model, data, np.array([0]), np.array([1.0]), EnvelopeSettings(), units[0])
    assert unscaled.commands == EnvelopeSettings().horizon_commands and np.rad2deg(data.qpos[0]) < 25.0
