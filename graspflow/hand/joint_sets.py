"""Joint sets as data: a named, ordered list of joints with the limits of each (radians).

The human models of the papers are joint sets (``gabiccini26``, ``contactpose23``), so is the iCub's
encoder set, any glove's subset of the human joints (:meth:`JointSet.subset`), and a robot hand's joints.
A joint whose range a source does not state is unbounded (-inf, inf), never zero.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from functools import cache

import numpy as np

from graspflow.hand.joints import CONTACTPOSE23, GABICCINI26, ICUB9, INNER_HAND_JOINTS
from graspflow.hand.limits import LIMITS_RAD


@dataclass(frozen=True, eq=False)
class JointSet:
    name: str
    joints: tuple[str, ...]
    lower: np.ndarray  # (n,) radians, -inf where unbounded
    upper: np.ndarray  # (n,) radians, +inf where unbounded

    @classmethod
    def from_limits(
        cls, name: str, joints: Iterable[str], limits: Mapping[str, tuple[float, float]] | None = None
    ) -> JointSet:
        """The joints in order, each with its (lower, upper) from ``limits`` or unbounded."""
        joints = tuple(joints)
        limits = limits or {}
        lower = np.array([limits.get(j, (-np.inf, np.inf))[0] for j in joints], dtype=float)
        upper = np.array([limits.get(j, (-np.inf, np.inf))[1] for j in joints], dtype=float)
        return cls(name, joints, lower, upper)

    def __post_init__(self) -> None:
        if len(set(self.joints)) != len(self.joints):
            raise ValueError(f"joint set {self.name}: a joint is listed twice")
        if self.lower.shape != (len(self.joints),) or self.upper.shape != (len(self.joints),):
            raise ValueError(f"joint set {self.name}: one lower and one upper limit per joint")
        if np.any(self.lower > self.upper):
            raise ValueError(f"joint set {self.name}: a lower limit exceeds its upper limit")

    def __len__(self) -> int:
        return len(self.joints)

    def __iter__(self) -> Iterator[str]:
        return iter(self.joints)

    def __contains__(self, joint: object) -> bool:
        return joint in self.joints

    def index(self, joints: Iterable[str]) -> np.ndarray:
        """Positions of ``joints`` in this set; a joint it does not have is a ValueError naming it."""
        position = {j: k for k, j in enumerate(self.joints)}
        missing = [j for j in joints if j not in position]
        if missing:
            raise ValueError(f"joint set {self.name} has no joint {missing[0]!r}")
        return np.array([position[j] for j in joints], dtype=np.int64)

    def limits(self, joints: Iterable[str] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper limits of ``joints`` (default: all) in that order."""
        if joints is None:
            return self.lower.copy(), self.upper.copy()
        k = self.index(list(joints))
        return self.lower[k], self.upper[k]

    def subset(self, joints: Iterable[str], name: str | None = None) -> JointSet:
        """The given joints of this set, in the order given, with their limits."""
        joints = tuple(joints)
        lower, upper = self.limits(joints)
        return JointSet(name or f"{self.name}[{len(joints)}]", joints, lower, upper)


@cache
def joint_sets() -> dict[str, JointSet]:
    """The joint sets graspflow knows by name."""
    human = JointSet.from_limits("gabiccini26", GABICCINI26, LIMITS_RAD)
    return {
        "gabiccini26": human,
        "inner24": human.subset(INNER_HAND_JOINTS, "inner24"),
        "contactpose23": human.subset(CONTACTPOSE23, "contactpose23"),
        # The iCub Grasp Dataset states no encoder ranges: unbounded.
        "icub9": JointSet.from_limits("icub9", ICUB9),
    }


def joint_set(name: str) -> JointSet:
    sets = joint_sets()
    if name not in sets:
        raise ValueError(f"unknown joint set {name!r} (known: {', '.join(sets)})")
    return sets[name]


def human_limits(joints: Iterable[str]) -> tuple[np.ndarray, np.ndarray]:
    """Limits of human joints (``gabiccini26`` names), in the order given."""
    return joint_set("gabiccini26").limits(joints)


def known_limits(joints: Iterable[str]) -> tuple[np.ndarray, np.ndarray]:
    """Limits of any joints: the human ranges of ``gabiccini26`` joints, unbounded for the others (a robot's
    encoders, whose ranges their data sets do not state)."""
    joints = tuple(joints)
    human = joint_set("gabiccini26")
    lower, upper = np.full(len(joints), -np.inf), np.full(len(joints), np.inf)
    known = [k for k, joint in enumerate(joints) if joint in human]
    lower[known], upper[known] = human.limits([joints[k] for k in known])
    return lower, upper
