"""Reference postures of classical grasp taxonomies, and naming an eigenspace after the nearest one."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from graspflow.errors import ConfigError
from graspflow.hand.joints import INNER_HAND_JOINTS
from graspflow.taxonomy.config import BUILT_IN_REFERENCES as _BUILT_IN

_FINGERS = ("index", "middle", "ring", "little")
_THUMB = ("cmc_flex", "cmc_abd", "cmc_rot", "mcp_flex", "mcp_abd", "ip_flex")


@dataclass(frozen=True)
class ReferencePosture:
    name: str
    taxonomy: str
    kind: str
    posture: np.ndarray  # (24,) radians, INNER_HAND_JOINTS order
    aliases: tuple[str, ...] = ()

    def answers_to(self, label: str) -> bool:
        return label == self.name or label in self.aliases


@dataclass(frozen=True)
class ReferenceSet:
    name: str
    source: str
    entries: tuple[ReferencePosture, ...]

    def matrix(self, joints: tuple[str, ...] = INNER_HAND_JOINTS) -> np.ndarray:
        """Reference postures over ``joints``; NaN where a joint is not an inner-hand joint (the wrist), which
        a reference posture does not fix."""
        position = {j: k for k, j in enumerate(INNER_HAND_JOINTS)}
        full = np.stack([e.posture for e in self.entries])
        out = np.full((len(self.entries), len(joints)), np.nan)
        for k, joint in enumerate(joints):
            if joint in position:
                out[:, k] = full[:, position[joint]]
        return out


def _posture(name: str, spec: dict, where: str) -> np.ndarray:
    degrees = dict.fromkeys(INNER_HAND_JOINTS, 0.0)
    fingers = spec.get("fingers", [0, 0, 0])
    for digit in _FINGERS:
        values = fingers.get(digit) if isinstance(fingers, dict) else fingers
        if values is None or len(values) != 3:
            raise ConfigError(f"{where}: types: {name}: fingers: need [mcp, pip, dip] for {digit}")
        for joint, value in zip(("mcp_flex", "pip_flex", "dip_flex"), values, strict=True):
            degrees[f"{digit}_{joint}"] = float(value)
    for digit, value in (spec.get("abduction") or {}).items():
        degrees[f"{digit}_mcp_abd"] = float(value)
    for digit, value in (spec.get("cmc") or {}).items():
        if digit not in ("ring", "little"):
            raise ConfigError(f"{where}: types: {name}: cmc: only ring and little have a CMC joint, got {digit!r}")
        degrees[f"{digit}_cmc_flex"] = float(value)
    thumb = spec.get("thumb")
    if thumb is None or len(thumb) != len(_THUMB):
        raise ConfigError(f"{where}: types: {name}: thumb: need the 6 values {list(_THUMB)}")
    for joint, value in zip(_THUMB, thumb, strict=True):
        degrees[f"thumb_{joint}"] = float(value)
    unknown = [k for k in degrees if k not in INNER_HAND_JOINTS]
    if unknown:
        raise ConfigError(f"{where}: types: {name}: unknown joint {unknown[0]!r}")
    return np.deg2rad([degrees[j] for j in INNER_HAND_JOINTS])


def load_references(name_or_path: str, base_dir: Path | None = None) -> ReferenceSet:
    """A built-in reference set by name (``cutkosky1989``) or a YAML file of the same form."""
    path = _BUILT_IN / f"{name_or_path}.yaml"
    if not path.is_file():
        path = Path(name_or_path)
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
    if not path.is_file():
        known = sorted(p.stem for p in _BUILT_IN.glob("*.yaml"))
        raise ConfigError(f"taxonomy: references: {name_or_path!r} is neither a built-in set {known} nor a file")
    raw = yaml.safe_load(path.read_text()) or {}
    types = raw.get("types")
    if not isinstance(types, dict) or not types:
        raise ConfigError(f"{path}: no 'types' mapping of reference postures")
    entries = tuple(
        ReferencePosture(
            name=name,
            taxonomy=str(spec.get("taxonomy", "")),
            kind=str(spec.get("kind", "")),
            posture=_posture(name, spec, str(path)),
            aliases=tuple(spec.get("aliases", ())),
        )
        for name, spec in types.items()
    )
    return ReferenceSet(path.stem, str(raw.get("source", "")), entries)


def distances_to_segment(references: np.ndarray, mean: np.ndarray, basis: np.ndarray, low, high) -> np.ndarray:
    """Distance of each reference posture to the part of an eigenspace its members occupy (see
    :func:`_offsets_to_segment`)."""
    return np.sqrt(np.nansum(_offsets_to_segment(references, mean, basis, low, high) ** 2, axis=1))


def _offsets_to_segment(references: np.ndarray, mean: np.ndarray, basis: np.ndarray, low, high) -> np.ndarray:
    """Each reference posture minus its nearest point on the part of an eigenspace its members occupy (NaN
    on the joints the references do not fix).

    The reference is projected onto the eigenspace and its coordinates clipped to the members' range,
    so that a line through the open hand does not claim every closed grasp lying on its extension.
    Joints a reference does not fix (NaN: the wrist) are free: the difference is over the joints it fixes,
    the projection a least-squares fit of the eigenspace to those joints.
    """
    fixed = np.all(np.isfinite(references), axis=0)
    if not fixed.any():
        raise ValueError("the reference postures share no joint with the eigenspace")
    refs, mean, basis = references[:, fixed], mean[fixed], np.atleast_2d(basis)[:, fixed]
    out = np.full(references.shape, np.nan)
    if basis.shape[0] == 0:
        out[:, fixed] = refs - mean
        return out
    if fixed.all():  # an orthonormal basis: the projection is the least-squares fit
        coordinates = (refs - mean) @ basis.T
    else:
        coordinates = np.linalg.lstsq(basis.T, (refs - mean).T, rcond=None)[0].T
    coordinates = np.clip(coordinates, low, high)
    out[:, fixed] = refs - (mean + coordinates @ basis)
    return out


def fitted_offset(
    references: np.ndarray, segments: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]], prior: float
) -> np.ndarray:
    """One posture offset for all of a subject's eigenspaces that brings them closest to their nearest
    references: a glove calibrated with a bias reads every grasp shifted by the same angles.

    Alternates between naming each shifted segment (mean, basis, low, high) after its nearest reference
    and the offset that minimises the squared distances to those references plus ``prior`` times its own
    square: ``prior`` counts as that many segments that want no offset, so that a few eigenspaces cannot
    pull it far. Joints the references do not fix keep offset 0."""
    offset = np.zeros(references.shape[1])
    for _ in range(50):
        wanted = []
        for mean, basis, low, high in segments:
            gaps = _offsets_to_segment(references, mean + offset, basis, low, high)
            wanted.append(gaps[np.argmin(np.nansum(gaps**2, axis=1))] + offset)
        updated = np.nan_to_num(np.sum(wanted, axis=0) / (len(segments) + prior))
        moved = np.max(np.abs(updated - offset))
        offset = updated
        if moved < 1e-6:
            break
    return offset
