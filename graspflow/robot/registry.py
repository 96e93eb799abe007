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
    :func:`graspflow.robot.hand.palm_alignment`)."""

    body: str
    distal: tuple[float, float, float]  # human x: along the middle metacarpal
    dorsal: tuple[float, float, float]  # human z: out of the back of the hand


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
    # source ("human": gabiccini26 names, "icub9": the iCub's encoders) -> robot joint ->
    # {source joint: gain, offset: value}
    joint_map: dict[Literal["human", "icub9"], dict[str, dict[str, float]]] = Field(default_factory=dict)

    @field_validator("digits")
    @classmethod
    def _has_middle(cls, digits):
        if "middle" not in digits or "thumb" not in digits:
            raise ValueError("a hand needs a thumb and a middle finger (the middle finger fixes origin and scale)")
        return digits


def known_hands() -> list[str]:
    return sorted(p.stem for p in _BUILT_IN.glob("*.yaml"))


@cache
def hand_spec(name: str) -> HandSpec:
    """The registry's description of a hand; an unknown name lists the known ones."""
    path = _BUILT_IN / f"{name}.yaml"
    if not path.is_file():
        raise ConfigError(f"map: unknown hand {name!r} (known: {', '.join(known_hands())})")
    try:
        return HandSpec.model_validate(yaml.safe_load(path.read_text()))
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise ConfigError(f"{path}: {where}: {first['msg']}") from None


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
    try:
        import mujoco_menagerie

        return Path(mujoco_menagerie.get(source.menagerie).xml(source.entry))
    except Exception as exc:  # no package, no network, or no such entry: one line either way
        raise InputError(
            f"map: hand {spec.name}: the model {source.menagerie}/{source.entry}.xml is not available "
            f"through the mujoco-menagerie package ({type(exc).__name__}: {exc})",
            hint="set MENAGERIE_ROOT (or map.menagerie_root) to a Menagerie checkout, or give map.hands.<hand>.model",
        ) from None
