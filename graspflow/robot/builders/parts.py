"""Pieces shared by the hand builders: a palm, capsule segments on hinges, fixed tendons, excludes."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

# The thumb's base frame in the palm frame (docs/hand_conventions.md): x radial (palm +y), y proximal
# (palm -x), z dorsal; a quarter turn about the palm's z.
THUMB_BASE_QUAT = (np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5))
FLEX = (0.0, 1.0, 0.0)  # a finger joint's flexion axis: the tip moves palmar
ABDUCT = (0.0, 0.0, 1.0)  # towards the thumb side (radial)
THUMB_FLEX = (0.0, 0.0, -1.0)  # the thumb's phalanges: the tip sweeps distally, towards the fingers
THUMB_OPPOSE = (0.0, 1.0, 0.0)  # the thumb swings out of the palm plane, palmar


@dataclass(frozen=True)
class JointSpec:
    name: str
    axis: tuple[float, float, float]
    range_deg: tuple[float, float]
    stiffness: float = 0.0  # N m / rad
    damping: float = 0.02  # N m s / rad
    armature: float = 1e-4  # kg m^2: keeps light segments stable at a 2 ms step


def finger_bases(geometry) -> dict[str, np.ndarray]:
    """Each finger's MCP centre in the palm frame of a :class:`graspflow.hand.model.HandGeometry` at rest."""
    return {
        "index": np.asarray(geometry.mcp["index"]),
        "middle": np.asarray(geometry.mcp["middle"]),
        "ring": np.asarray(geometry.cmc["ring"]) + np.asarray(geometry.metacarpal["ring"]),
        "little": np.asarray(geometry.cmc["little"]) + np.asarray(geometry.metacarpal["little"]),
    }


def new_spec(model_name: str) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.modelname = model_name
    spec.compiler.degree = False
    spec.option.timestep = 0.002
    return spec


def add_palm(spec: mujoco.MjSpec, half_size, centre, name: str = "palm") -> mujoco.MjsBody:
    palm = spec.worldbody.add_body(name=name)
    palm.add_geom(
        name=f"{name}_box",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(half_size),
        pos=list(centre),
        rgba=[0.7, 0.7, 0.75, 1],
    )
    return palm


def add_segment(
    parent: mujoco.MjsBody,
    name: str,
    pos,
    length: float,
    radius: float,
    joints: list[JointSpec],
    quat=(1.0, 0.0, 0.0, 0.0),
) -> mujoco.MjsBody:
    """A body at ``pos`` (parent frame) on its hinges, with a capsule from its origin to ``length`` along x."""
    body = parent.add_body(name=name, pos=list(pos), quat=list(quat))
    for joint in joints:
        body.add_joint(
            name=joint.name,
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=list(joint.axis),
            range=list(np.deg2rad(joint.range_deg)),
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            stiffness=joint.stiffness,
            damping=joint.damping,
            armature=joint.armature,
        )
    if length <= 0:  # a joint-only body (a spread or opposition axis): a small mass keeps it simulable
        body.mass, body.inertia, body.explicitinertial = 1e-3, [1e-8, 1e-8, 1e-8], True
    else:
        body.add_geom(
            name=f"{name}_capsule",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[0.0, 0.0, 0.0, length, 0.0, 0.0],
            size=[radius, 0.0, 0.0],
            rgba=[0.3, 0.3, 0.35, 1],
        )
    return body


def add_fixed_tendon(spec: mujoco.MjSpec, name: str, terms: dict[str, float]) -> None:
    """A tendon whose length is ``sum(coefficient * joint)``: one motor driving several joints."""
    tendon = spec.add_tendon(name=name)
    for joint, coefficient in terms.items():
        tendon.wrap_joint(joint, coefficient)


def couple(spec: mujoco.MjSpec, follower: str, leader: str, ratio: float, solref) -> None:
    """follower = ratio * leader, as a joint equality constraint."""
    spec.add_equality(
        name=f"{follower}_follows_{leader}",
        type=mujoco.mjtEq.mjEQ_JOINT,
        name1=follower,
        name2=leader,
        data=[0.0, ratio] + [0.0] * 10,
        solref=list(solref),
    )


def exclude_pairs(spec: mujoco.MjSpec, bodies: list[str]) -> None:
    """No contacts between any two of ``bodies`` (segments that overlap by construction)."""
    for k, first in enumerate(bodies):
        for second in bodies[k + 1 :]:
            spec.add_exclude(bodyname1=first, bodyname2=second)
