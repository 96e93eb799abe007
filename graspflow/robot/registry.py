"""The hand registry: one YAML description per robot hand, shipped with the package.

A description says where the hand's model comes from (a MuJoCo Menagerie entry or a file), how its
palm frame sits against the human palm frame of docs/hand_conventions.md, which body ends each digit,
which joints the retargeting holds fixed, which joints move together, and the joint tables that map
human (``gabiccini26`` names) or iCub encoder (``icub9``) angles onto its joints.
"""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path
from typing import Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from graspflow.errors import ConfigError, InputError

_BUILT_IN = Path(__file__).parent / "hands"
DIGITS = ("thumb", "index", "middle", "ring", "little")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ModelSource(_Strict):
    """Where the model comes from: a Menagerie robot (name and entry), a file, or one of graspflow's
    builders (:mod:`graspflow.robot.builders`) for hands without a public MuJoCo model."""

    menagerie: str | None = None  # the package's robot name, e.g. wonik_allegro
    entry: str = "right_hand"  # the entry point (model file) of a right hand
    path: str | None = None
    builder: Literal["icub", "rbo3"] | None = None


class PalmFrame(_Strict):
    """The human palm frame's axes in the model frame at the zero posture; its origin is derived (see
    :func:`graspflow.robot.hand.palm_alignment`). A left hand's frame is the mirror image: its radial
    axis is x cross z instead of z cross x."""

    body: str
    distal: tuple[float, float, float]  # human x: along the middle metacarpal
    dorsal: tuple[float, float, float]  # human z: out of the back of the hand
    side: Literal["right", "left"] = "right"


class LeftModel(_Strict):
    """The mirror-image left hand of a right hand's model (``<hand>_left`` in the registry): its model,
    how its names differ (a prefix of the right model's names -> the left's, e.g. Shadow's rh_ -> lh_),
    and the joints whose positive direction is the mirror of the right's negative one (Allegro's finger
    spread), so that the right hand's joint tables carry over with those gains negated."""

    model: ModelSource
    rename: dict[str, str] = Field(default_factory=dict)
    negate: tuple[str, ...] = ()  # left-model joint names


class Digit(_Strict):
    tip_body: str  # the body whose farthest collision geometry is the fingertip
    base_joint: str  # the joint at the digit's base; the middle finger's fixes origin and scale


class HandSpec(_Strict):
    name: str
    title: str
    source: str  # where the model and its numbers come from
    model: ModelSource
    palm: PalmFrame
    digits: dict[Literal["thumb", "index", "middle", "ring", "little"], Digit]
    scale: float | None = Field(default=None, gt=0)  # None: derived from the middle finger's length
    fixed_joints: tuple[str, ...] = ()  # set by the joint table only, never by the tip retargeting
    # follower joint -> {leader joint: ratio}: joints that move together in free motion although the model
    # has no equality constraint for them (a soft finger's segments); the model's own joint equalities
    # are read from the model
    couplings: dict[str, dict[str, float]] = Field(default_factory=dict)
    # the actuators that kinematic enveloping closes (graspflow.sim.envelope), with the sign of a closing
    # control change: the flexion servos, not spread, rotation or the wrist
    envelope: dict[str, Literal[-1, 1]] = Field(default_factory=dict)
    # joint -> value (rad): the open hand a grasp trial starts from where it is not the rest posture (every
    # joint at zero clipped into its range); joints not named stay at rest
    open: dict[str, float] = Field(default_factory=dict)
    # source ("human": gabiccini26 names, "icub9": the iCub's encoders) -> robot joint ->
    # {source joint: gain, offset: value}
    joint_map: dict[Literal["human", "icub9"], dict[str, dict[str, float]]] = Field(default_factory=dict)
    left: LeftModel | None = None  # a right hand's left counterpart, where its model exists

    @field_validator("digits")
    @classmethod
    def _has_middle(cls, digits):
        if "middle" not in digits or "thumb" not in digits:
            raise ValueError("a hand needs a thumb and a middle finger (the middle finger fixes origin and scale)")
        return digits


LEFT = "_left"


def known_hands() -> list[str]:
    """The registry's hands, with ``<hand>_left`` for those that have a left model."""
    names = sorted(p.stem for p in _BUILT_IN.glob("*.yaml"))
    return sorted(names + [f"{name}{LEFT}" for name in names if _read_spec(name).left is not None])


@cache
def hand_spec(name: str) -> HandSpec:
    """The registry's description of a hand; an unknown name lists the known ones."""
    if name.endswith(LEFT) and (_BUILT_IN / f"{name[: -len(LEFT)]}.yaml").is_file():
        right = _read_spec(name[: -len(LEFT)])
        if right.left is not None:
            return left_spec(right)
    if not (_BUILT_IN / f"{name}.yaml").is_file():
        raise ConfigError(f"map: unknown hand {name!r} (known: {', '.join(known_hands())})")
    return _read_spec(name)


@cache
def _read_spec(name: str) -> HandSpec:
    path = _BUILT_IN / f"{name}.yaml"
    try:
        return HandSpec.model_validate(yaml.safe_load(path.read_text()))
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise ConfigError(f"{path}: {where}: {first['msg']}") from None


def left_spec(right: HandSpec) -> HandSpec:
    """The left counterpart of a right hand: its model, every body, joint and actuator name renamed, the
    palm frame mirrored, and the joint tables' gains negated for the joints the left model turns the
    other way."""
    left = right.left

    def named(text: str) -> str:
        for old, new in left.rename.items():
            if text.startswith(old):
                return new + text[len(old) :]
        return text

    def table(rows: dict[str, dict[str, float]]) -> dict[str, dict[str, float]]:
        flipped = {}
        for joint, terms in rows.items():
            sign = -1.0 if named(joint) in left.negate else 1.0
            flipped[named(joint)] = {source: sign * value for source, value in terms.items()}
        return flipped

    return right.model_copy(
        update={
            "name": f"{right.name}{LEFT}",
            "title": right.title.replace("(right)", "(left)"),
            "source": f"{right.source}; the left model, {left.model.menagerie}/{left.model.entry}",
            "model": left.model,
            "palm": right.palm.model_copy(update={"body": named(right.palm.body), "side": "left"}),
            "digits": {
                digit: Digit(tip_body=named(d.tip_body), base_joint=named(d.base_joint))
                for digit, d in right.digits.items()
            },
            "fixed_joints": tuple(named(j) for j in right.fixed_joints),
            "couplings": {
                named(f): {named(leader): ratio for leader, ratio in leaders.items()}
                for f, leaders in right.couplings.items()
            },
            "envelope": {named(a): sign for a, sign in right.envelope.items()},
            "open": {named(j): value for j, value in right.open.items()},
            "joint_map": {source: table(rows) for source, rows in right.joint_map.items()},
            "left": None,
        }
    )


def locate_model(spec: HandSpec, *, path: Path | None = None, menagerie_root: Path | None = None) -> Path | None:
    """The model file of a hand: ``path`` if given, else the Menagerie entry under ``menagerie_root``
    (or ``$MENAGERIE_ROOT``), else the ``mujoco-menagerie`` package's cache; None for a hand that
    graspflow builds itself."""
    source = spec.model
    if path is None and source.builder is not None:
        return None
    if path is not None or source.path is not None:
        chosen = Path(path or source.path)
        if not chosen.is_file():
            raise InputError(f"map: hand {spec.name}: no model file {chosen}")
        return chosen
    if source.menagerie is None:
        raise ConfigError(f"map: hand {spec.name}: its registry entry names no Menagerie robot, path or builder")
    root = menagerie_root or (Path(os.environ["MENAGERIE_ROOT"]) if os.environ.get("MENAGERIE_ROOT") else None)
    if root is not None:
        candidate = root / source.menagerie / f"{source.entry}.xml"
        if not candidate.is_file():
            raise InputError(
                f"map: hand {spec.name}: no {candidate} (MENAGERIE_ROOT={root} should hold the Menagerie "
                f"folder {source.menagerie}/)"
            )
        return candidate
    hint = "set MENAGERIE_ROOT (or map.menagerie_root) to a Menagerie checkout, or give map.hands.<hand>.model"
    try:
        import mujoco_menagerie
    except ImportError:
        raise InputError(
            f"map: hand {spec.name}: the model {source.menagerie}/{source.entry}.xml is not found: MENAGERIE_ROOT "
            "is not set and the mujoco-menagerie package is not installed",
            hint=hint,
        ) from None
    try:
        return Path(mujoco_menagerie.get(source.menagerie).xml(source.entry))
    except mujoco_menagerie.DownloadError:  # a model it has not cached, and no network to fetch it
        raise InputError(
            f"map: hand {spec.name}: the model {source.menagerie}/{source.entry}.xml is not found: "
            "MENAGERIE_ROOT is not set and the mujoco-menagerie package has no copy of it on this machine",
            hint=hint,
        ) from None
    except Exception as exc:  # an entry it does not know, a damaged cache: one line either way
        raise InputError(
            f"map: hand {spec.name}: the mujoco-menagerie package cannot give the model "
            f"{source.menagerie}/{source.entry}.xml ({type(exc).__name__}: {' '.join(str(exc).split())})",
            hint=hint,
        ) from None
