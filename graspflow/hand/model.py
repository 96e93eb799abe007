"""The fit stage's hand model: a 32-joint tree (6 palm-pose + 26 ``gabiccini26`` joints) with
subject geometry as parameters, markers or keypoints attached to its segments.

The eigenspaces paper, section 2: "a fully parameterized 26 DoFs kinematic hand model" whose calibration estimates
"bone lengths and position of the markers with respect to bones" plus soft-tissue coefficients. The
``contactpose23`` model of the contactpose paper is the same tree with the wrist and the thumb CMC rotation locked.
Frames and signs are in docs/hand_conventions.md; the model is written independently of the virtual
lab's anatomy (its own proportions, untilted nominal axes, its own soft-tissue model).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cache

import numpy as np

from graspflow.hand import kinematics as kin
from graspflow.hand.joint_sets import JointSet, joint_set
from graspflow.hand.joints import CONTACTPOSE23

ROOT_JOINTS: tuple[str, ...] = ("root_tx", "root_ty", "root_tz", "root_rz", "root_ry", "root_rx")
FINGERS = ("index", "middle", "ring", "little")
_EX, _EY, _EZ = np.eye(3)


def _chain(digit: str) -> tuple[str, ...]:
    cmc = (f"{digit}_cmc_flex",) if digit in ("ring", "little") else ()
    return (*cmc, f"{digit}_mcp_abd", f"{digit}_mcp_flex", f"{digit}_pip_flex", f"{digit}_dip_flex")


THUMB_CHAIN = ("thumb_cmc_flex", "thumb_cmc_abd", "thumb_cmc_rot", "thumb_mcp_abd", "thumb_mcp_flex", "thumb_ip_flex")


@dataclass(frozen=True, eq=False)
class KinematicTree:
    """The joints of a hand model in tree order (every parent before its children): the free pose of its
    root first, then the joints of its joint set, which carries their limits."""

    name: str
    joints: tuple[str, ...]
    root_joints: tuple[str, ...]
    joint_set: JointSet

    def __post_init__(self) -> None:
        if self.joints[: len(self.root_joints)] != self.root_joints:
            raise ValueError(f"tree {self.name}: the root pose must come first")
        if sorted(self.joints[len(self.root_joints) :]) != sorted(self.joint_set.joints):
            raise ValueError(f"tree {self.name}: its joints are not those of {self.joint_set.name}")

    def __len__(self) -> int:
        return len(self.joints)

    def index(self, names) -> np.ndarray:
        position = {name: k for k, name in enumerate(self.joints)}
        return np.array([position[n] for n in names], dtype=np.int64)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds in tree order (the root pose unbounded)."""
        lower = np.full(len(self.joints), -np.inf)
        upper = np.full(len(self.joints), np.inf)
        k = self.index(self.joint_set.joints)
        lower[k], upper[k] = self.joint_set.limits()
        return lower, upper

    def free_except(self, locked) -> np.ndarray:
        """Tree indices of every joint but ``locked``."""
        return np.array([k for k, name in enumerate(self.joints) if name not in set(locked)], dtype=np.int64)


@cache
def human_tree() -> KinematicTree:
    """The fit's human hand: the 6-DoF palm pose, then the 26 ``gabiccini26`` joints."""
    joints = (*ROOT_JOINTS, "wrist_flex", "wrist_dev", *THUMB_CHAIN, *(j for d in FINGERS for j in _chain(d)))
    return KinematicTree("human32", joints, ROOT_JOINTS, joint_set("gabiccini26"))


# Segment name -> the joint whose frame it moves with.
SEGMENT_JOINT: dict[str, str] = {
    "forearm": "root_rx",
    "palm": "wrist_dev",
    "thumb_metacarpal": "thumb_cmc_rot",
    "thumb_proximal": "thumb_mcp_flex",
    "thumb_distal": "thumb_ip_flex",
    **{f"{d}_metacarpal": f"{d}_cmc_flex" for d in ("ring", "little")},
    **{f"{d}_proximal": f"{d}_mcp_flex" for d in FINGERS},
    **{f"{d}_middle": f"{d}_pip_flex" for d in FINGERS},
    **{f"{d}_distal": f"{d}_dip_flex" for d in FINGERS},
}
SEGMENTS = tuple(SEGMENT_JOINT)
# Segments with a length along local x (the distance to the next joint or the tip).
LENGTH_SEGMENTS = (
    "thumb_metacarpal",
    "thumb_proximal",
    "thumb_distal",
    *(f"{d}_{p}" for d in FINGERS for p in ("proximal", "middle", "distal")),
)

# The fitter's nominal proportions (fractions of hand length), rounded from published ratios of
# phalanx and metacarpal lengths to hand length. Calibration adapts them to the subject.
_NOMINAL_LENGTH = {
    "index": (0.24, 0.14, 0.10),
    "middle": (0.26, 0.16, 0.10),
    "ring": (0.24, 0.15, 0.10),
    "little": (0.19, 0.11, 0.09),
    "thumb": (0.24, 0.18, 0.13),
}
_NOMINAL_MCP = {"index": (0.46, 0.10, 0.0), "middle": (0.49, 0.0, 0.0)}
_NOMINAL_CMC = {"ring": (0.07, -0.06, -0.004), "little": (0.06, -0.115, -0.01), "thumb": (0.11, 0.08, -0.04)}
_NOMINAL_MC = {"ring": (0.39, -0.03, 0.0), "little": (0.355, -0.055, 0.0)}
_CMC_AXIS_DEG = {"ring": 20.0, "little": 30.0}


@dataclass
class HandGeometry:
    """A subject's bones: where each digit starts in the palm and how long its segments are (metres)."""

    lengths: dict[str, float]
    mcp: dict[str, np.ndarray]  # index, middle: MCP centre in the palm frame
    cmc: dict[str, np.ndarray]  # ring, little, thumb: CMC centre in the palm frame
    metacarpal: dict[str, np.ndarray]  # ring, little: MCP centre in the metacarpal frame
    thumb_base: np.ndarray = field(default_factory=lambda: np.zeros(3))  # rotation vector on the nominal base
    # Small tilts (2 per joint, radians) of the thumb's joint axes away from their nominal directions:
    # the thumb's axes are the least standard of the hand and a fixed axis costs degrees there.
    axis_tilts: np.ndarray = field(default_factory=lambda: np.zeros((len(TILTED_JOINTS), 2)))

    @classmethod
    def nominal(cls, hand_length_m: float = 0.185) -> HandGeometry:
        L = hand_length_m
        lengths = {}
        for digit, parts in _NOMINAL_LENGTH.items():
            names = ("metacarpal", "proximal", "distal") if digit == "thumb" else ("proximal", "middle", "distal")
            lengths.update({f"{digit}_{n}": f * L for n, f in zip(names, parts, strict=True)})
        return cls(
            lengths=lengths,
            mcp={d: np.array(v) * L for d, v in _NOMINAL_MCP.items()},
            cmc={d: np.array(v) * L for d, v in _NOMINAL_CMC.items()},
            metacarpal={d: np.array(v) * L for d, v in _NOMINAL_MC.items()},
        )

    # --- a flat vector for calibration --------------------------------------------------------
    def to_vector(self) -> np.ndarray:
        return np.concatenate(
            [
                [self.lengths[s] for s in LENGTH_SEGMENTS],
                *(self.mcp[d] for d in ("index", "middle")),
                *(self.cmc[d] for d in ("ring", "little", "thumb")),
                *(self.metacarpal[d] for d in ("ring", "little")),
                self.thumb_base,
                self.axis_tilts.ravel(),
            ]
        )

    def prior_sd(self, length_fraction: float) -> np.ndarray:
        """Prior standard deviation of each entry of :meth:`to_vector` for calibration."""
        n_positions = 3 * 7
        return np.r_[
            np.abs(self.to_vector()[: len(LENGTH_SEGMENTS)]) * length_fraction,
            np.full(n_positions, 0.006),  # digit bases, metres
            np.full(3, 0.2),  # thumb base orientation, radians
            np.full(2 * len(TILTED_JOINTS), np.deg2rad(4.0)),  # axis tilts
        ]

    @classmethod
    def from_vector(cls, v: np.ndarray) -> HandGeometry:
        n = len(LENGTH_SEGMENTS)
        k = iter(range(n, len(v), 3))
        take = lambda: v[next(k) :][:3].copy()  # noqa: E731
        lengths = {s: float(x) for s, x in zip(LENGTH_SEGMENTS, v[:n], strict=True)}
        mcp = {d: take() for d in ("index", "middle")}
        cmc = {d: take() for d in ("ring", "little", "thumb")}
        metacarpal = {d: take() for d in ("ring", "little")}
        thumb_base = take()
        tilts = v[n + 3 * 8 :].reshape(len(TILTED_JOINTS), 2).copy()
        return cls(lengths, mcp, cmc, metacarpal, thumb_base, tilts)


TILTED_JOINTS = ("thumb_cmc_flex", "thumb_cmc_abd", "thumb_cmc_rot", "thumb_mcp_abd", "thumb_mcp_flex")


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors: np.cross's arithmetic (each product rounded, then the difference) without
    its general-shape overhead, which dominated a calibration's finite differences."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _tilt(axis: np.ndarray, tilt: np.ndarray) -> np.ndarray:
    """``axis`` turned by the two small angles of ``tilt`` towards two directions orthogonal to it."""
    helper = _EX if abs(axis[0]) < 0.9 else _EY
    u = _cross(axis, helper)
    u /= np.linalg.norm(u)
    w = _cross(axis, u)
    tilted = axis + tilt[0] * u + tilt[1] * w
    return tilted / np.linalg.norm(tilted)


def _rotvec(v: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(v))
    if angle < 1e-12:
        return np.eye(3)
    return kin._rotation(v / angle, angle)


@cache
def _nominal_thumb_base() -> np.ndarray:
    """Thumb base at zero: x radial (+y of the palm), z dorsal, tipped 15 deg palmar (read only: cached)."""
    base = np.column_stack([_EY, -_EX, _EZ])
    rotation = kin._rotation(_EX, np.deg2rad(-15.0)) @ base
    rotation.flags.writeable = False
    return rotation


@dataclass(frozen=True)
class PointLayout:
    """Markers or keypoints on the model: segment, offset in the segment frame, skin joint."""

    name: str
    points: tuple[str, ...]
    segments: tuple[str, ...]
    offsets: np.ndarray  # (n, 3) metres
    sta_joints: tuple[str | None, ...]
    rigid_root: tuple[bool, ...]  # on forearm or palm (not near a joint): enough of them fix the pose

    def select(self, names: list[str]) -> PointLayout:
        idx = [self.points.index(n) for n in names]
        return replace(
            self,
            points=tuple(names),
            segments=tuple(self.segments[i] for i in idx),
            offsets=self.offsets[idx],
            sta_joints=tuple(self.sta_joints[i] for i in idx),
            rigid_root=tuple(self.rigid_root[i] for i in idx),
        )


@dataclass
class HandModel:
    """Geometry + layout -> the arrays of :mod:`graspflow.hand.kinematics`, plus joint bookkeeping."""

    geometry: HandGeometry
    layout: PointLayout
    offsets: np.ndarray  # (n_points, 3) current marker offsets (calibrated)
    sta: np.ndarray  # (n_points, 4) soft-tissue coefficients (zero = no compensation)
    tree: KinematicTree = field(default_factory=human_tree)

    @classmethod
    def create(cls, layout: PointLayout, geometry: HandGeometry | None = None) -> HandModel:
        return cls(geometry or HandGeometry.nominal(), layout, layout.offsets.copy(), np.zeros((len(layout.points), 4)))

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.tree.joints

    def arrays(self):
        """(parent, kind, axis, fixed, seg, offset, sta_joint, sta, ancestors) for the compiled kernels."""
        g = self.geometry
        index = {name: k for k, name in enumerate(self.tree.joints)}
        n = len(self.tree)
        parent = np.full(n, -1, dtype=np.int64)
        kind = np.zeros(n, dtype=np.int64)
        axis = np.zeros((n, 3))
        fixed = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
        for k in range(len(ROOT_JOINTS)):
            parent[k] = k - 1
            kind[k] = 1 if k < 3 else 0
            axis[k] = (_EX, _EY, _EZ, _EZ, _EY, _EX)[k]

        def link(name, parent_name, direction, origin=None, rotation=None):
            j = index[name]
            parent[j] = index[parent_name]
            axis[j] = direction
            if origin is not None:
                fixed[j, :3, 3] = origin
            if rotation is not None:
                fixed[j, :3, :3] = rotation

        link("wrist_flex", "root_rx", _EY)
        link("wrist_dev", "wrist_flex", -_EZ)
        link("thumb_cmc_flex", "wrist_dev", -_EZ, g.cmc["thumb"], _nominal_thumb_base() @ _rotvec(g.thumb_base))
        link("thumb_cmc_abd", "thumb_cmc_flex", _EY)
        link("thumb_cmc_rot", "thumb_cmc_abd", _EX)
        link("thumb_mcp_abd", "thumb_cmc_rot", _EZ, (g.lengths["thumb_metacarpal"], 0, 0))
        link("thumb_mcp_flex", "thumb_mcp_abd", _EY)
        link("thumb_ip_flex", "thumb_mcp_flex", _EY, (g.lengths["thumb_proximal"], 0, 0))
        for d in FINGERS:
            if d in ("ring", "little"):
                a = np.deg2rad(_CMC_AXIS_DEG[d])
                link(f"{d}_cmc_flex", "wrist_dev", np.array([np.sin(a), np.cos(a), 0.0]), g.cmc[d])
                link(f"{d}_mcp_abd", f"{d}_cmc_flex", _EZ, g.metacarpal[d])
            else:
                link(f"{d}_mcp_abd", "wrist_dev", _EZ, g.mcp[d])
            link(f"{d}_mcp_flex", f"{d}_mcp_abd", _EY)
            link(f"{d}_pip_flex", f"{d}_mcp_flex", _EY, (g.lengths[f"{d}_proximal"], 0, 0))
            link(f"{d}_dip_flex", f"{d}_pip_flex", _EY, (g.lengths[f"{d}_middle"], 0, 0))
        for joint, tilt in zip(TILTED_JOINTS, g.axis_tilts, strict=True):
            axis[index[joint]] = _tilt(axis[index[joint]], tilt)
        seg = np.array([index[SEGMENT_JOINT[s]] for s in self.layout.segments], dtype=np.int64)
        sta_joint = np.array([index[j] if j else -1 for j in self.layout.sta_joints], dtype=np.int64)
        ancestors = kin.ancestor_mask(parent, seg)
        return parent, kind, axis, fixed, seg, self.offsets, sta_joint, self.sta, ancestors

    def points(self, q_tree: np.ndarray) -> np.ndarray:
        """Point positions (n_frames, n_points, 3) for postures in tree order (n_frames, 32)."""
        parent, kind, axis, fixed, seg, offset, sta_joint, sta, _ = self.arrays()
        return kin.points_batch(np.atleast_2d(q_tree), parent, kind, axis, fixed, seg, offset, sta_joint, sta)

    def points_and_jacobian(self, q_tree: np.ndarray, arrays=None):
        a = arrays or self.arrays()
        return kin.points_and_jacobian(q_tree, *a)


CONTACTPOSE23_LOCKED = ("wrist_flex", "wrist_dev", "thumb_cmc_rot")
assert set(human_tree().joints[6:]) - set(CONTACTPOSE23_LOCKED) == set(CONTACTPOSE23)
