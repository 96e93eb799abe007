"""Export a (calibrated) hand model as MJCF with capsule geometry, for the simulation stage.

Every joint of the tree becomes one body with one joint (slide or hinge), so that MuJoCo's forward
kinematics reproduces :mod:`graspflow.hand.kinematics` exactly; the segment geometry is a capsule
from each segment's joint to its distal end, and the palm a box spanning the wrist and the knuckles.
"""

from __future__ import annotations

import numpy as np

from graspflow.hand.model import LENGTH_SEGMENTS, SEGMENT_JOINT, HandModel

_RADIUS = {"proximal": 0.009, "middle": 0.008, "distal": 0.007, "metacarpal": 0.010}


def _quat(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    import mujoco

    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, dtype=np.float64).ravel())
    return quat


def to_mjcf(model: HandModel, *, name: str = "graspflow_hand") -> str:
    """MJCF text of the hand: root slides and hinges, then the 26 joints, capsules on every segment."""
    parent, kind, axis, fixed, *_ = model.arrays()
    joints = model.tree.joints
    lower, upper = model.tree.bounds()
    segment_of_joint = {j: s for s, j in SEGMENT_JOINT.items()}
    children: dict[int, list[int]] = {k: [] for k in range(-1, len(joints))}
    for j, p in enumerate(parent):
        children[int(p)].append(j)
    g = model.geometry

    def geoms(j: int) -> str:
        segment = segment_of_joint.get(joints[j])
        if segment is None:
            return ""
        if segment == "palm":
            knuckles = np.array(
                [
                    g.mcp["index"],
                    g.mcp["middle"],
                    g.cmc["ring"] + g.metacarpal["ring"],
                    g.cmc["little"] + g.metacarpal["little"],
                ]
            )
            half = np.array(
                [knuckles[:, 0].max() / 2, (knuckles[:, 1].max() - knuckles[:, 1].min()) / 2 + 0.008, 0.012]
            )
            centre = np.array([half[0], knuckles[:, 1].mean(), -0.004])
            return f'<geom name="palm" type="box" pos="{_fmt(centre)}" size="{_fmt(half)}"/>'
        if segment == "forearm":
            return '<geom name="forearm" type="capsule" fromto="-0.20 0 0 -0.02 0 0" size="0.025"/>'
        if segment in LENGTH_SEGMENTS:
            radius = _RADIUS[segment.split("_")[-1]]
            return (
                f'<geom name="{segment}" type="capsule" fromto="0 0 0 {g.lengths[segment]:.6f} 0 0" size="{radius}"/>'
            )
        if segment.endswith("metacarpal"):  # ring/little metacarpals: to their MCP
            digit = segment.split("_")[0]
            return (
                f'<geom name="{segment}" type="capsule" fromto="0 0 0 {_fmt(g.metacarpal[digit])}" '
                f'size="{_RADIUS["metacarpal"]}"/>'
            )
        return ""

    def body(j: int, depth: int) -> str:
        pad = "  " * depth
        joint_type = "slide" if kind[j] == 1 else "hinge"
        limited = np.isfinite(lower[j]) and np.isfinite(upper[j])
        limit = f' range="{lower[j]:.6f} {upper[j]:.6f}"' if limited else ""
        inner = "".join(body(c, depth + 1) for c in children[j])
        # A body that only carries a joint of a multi-axis articulation gets a tiny inertia of its own.
        shape = geoms(j) or '<inertial pos="0 0 0" mass="0.0005" diaginertia="1e-8 1e-8 1e-8"/>'
        return (
            f'{pad}<body name="{joints[j]}" pos="{_fmt(fixed[j, :3, 3])}" quat="{_fmt(_quat(fixed[j, :3, :3]))}">\n'
            f'{pad}  <joint name="{joints[j]}" type="{joint_type}" axis="{_fmt(axis[j])}"{limit}/>\n'
            f"{pad}  {shape}\n{inner}{pad}</body>\n"
        )

    tree = "".join(body(c, 2) for c in children[-1])
    return (
        f'<mujoco model="{name}">\n  <compiler angle="radian"/>\n'
        f'  <default><geom rgba="0.85 0.7 0.6 1" density="1000"/><joint damping="0.05"/></default>\n'
        f"  <worldbody>\n{tree}  </worldbody>\n</mujoco>\n"
    )


def _fmt(values) -> str:
    return " ".join(f"{float(v):.12g}" for v in np.ravel(values))
