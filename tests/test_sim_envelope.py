"""Kinematic enveloping (Algorithm 1) on one servoed link: it stalls at a block, runs to its limit when
nothing blocks it, and a block that is not the object is not an envelope."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from graspflow.sim.envelope import EnvelopeSettings, envelope


def _one_joint(wall_deg, with_object: bool = False):
    """A link on a servoed hinge (0-120 deg); optionally a post that stops it at ``wall_deg`` and an object
    (a free box of its own, out of the link's reach)."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.gravity = [0.0, 0.0, 0.0]
    link = spec.worldbody.add_body(name="link")
    link.add_joint(name="hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1], range=[0, np.deg2rad(120)])
    link.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0.01, 0, 0, 0.1, 0, 0], size=[0.01, 0, 0], mass=0.05)
    if wall_deg is not None:  # the post's edge meets the link's side at wall_deg
        angle = np.deg2rad(wall_deg) + np.arcsin(0.02 / 0.08)
        spec.worldbody.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[0.01, 0.02, 0],
            pos=[0.08 * np.cos(angle), 0.08 * np.sin(angle), 0],
        )
    if with_object:
        box = spec.worldbody.add_body(name="object", pos=[0.0, -0.3, 0.0])
        box.add_freejoint()
        box.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 0.02, 0.02], mass=0.1)
    servo = spec.add_actuator(name="servo", trntype=mujoco.mjtTrn.mjTRN_JOINT, target="hinge")
    servo.set_to_position(kp=2.0)
    servo.ctrlrange, servo.ctrllimited = [0.0, np.deg2rad(120)], mujoco.mjtLimited.mjLIMITED_TRUE
    servo.forcerange, servo.forcelimited = [-0.5, 0.5], mujoco.mjtLimited.mjLIMITED_TRUE
    model = spec.compile()
    return model, mujoco.MjData(model)


def test_enveloping_stalls_within_one_increment_of_a_block():
    model, data = _one_joint(40.0)
    result = envelope(model, data, np.array([0]), np.array([1.0]))
    assert result.success and result.ended_by == "stationary" and result.stationary == result.needed == 1
    assert abs(np.rad2deg(data.qpos[0]) - 40.0) < EnvelopeSettings().increment_deg


def test_enveloping_ends_at_the_limits_when_nothing_blocks():
    model, data = _one_joint(None)
    result = envelope(model, data, np.array([0]), np.array([1.0]))
    assert not result.success and result.ended_by == "limits"
    assert np.rad2deg(data.qpos[0]) == pytest.approx(120.0, abs=1.0)  # at the (soft) limit


def test_a_joint_the_table_stops_is_not_stationary():
    """A link stalled by something other than the object (the post is world geometry, like the table) has
    enveloped nothing: it is not stationary, its target runs on to the limit (80 degrees ahead of the
    link) and its squeeze on the post stays at the forcerange. Taken from above, the fingers of the Allegro
    and the LEAP meet the table like this 10-12 cm beyond the mouse's far side."""
    model, data = _one_joint(40.0, with_object=True)
    result = envelope(model, data, np.array([0]), np.array([1.0]), object_body=model.body("object").id)
    assert not result.success and result.stationary == 0 and result.ended_by == "limits"
    assert abs(np.rad2deg(data.qpos[0]) - 40.0) < EnvelopeSettings().increment_deg  # the post holds it
    assert np.rad2deg(data.ctrl[0]) == pytest.approx(120.0)
    assert abs(data.actuator_force[0]) == pytest.approx(0.5, abs=1e-6)
