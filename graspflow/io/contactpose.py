"""ContactPose (Brahmbhatt et al., ECCV 2020) grasp annotations and the dataset index.

``annotations.json`` holds ``hands``: two entries, left then right, each with ``valid``, ``joints``
(21 x 3, metres, OpenPose order: wrist, then 4 per digit from base to tip) and, in the newer schema,
``moving``. Newer files also carry ``participant``, ``object`` and ``instruction``; older ones only
the hands, so those come from the path (``full<p>_<intent>/<object>/annotations.json`` or the flat
name ``full<p>_<intent>_<object>[.<version>].json``).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from graspflow.errors import InputError
from graspflow.io.markers import CAPTURE_VOLUME_M

HAND_SIDES = ("left", "right")  # order of ContactPose's hands list
N_KEYPOINTS = 21
INTENTS = ("use", "handoff")
_FLAT_NAME = re.compile(r"^full(?P<participant>\d+)_(?P<intent>use|handoff)_(?P<object>.+?)(?:\.[0-9a-f]{5,40})?$")
_FOLDER_NAME = re.compile(r"^full(?P<participant>\d+)_(?P<intent>use|handoff)$")
# A ContactPose hand spans roughly 10-25 cm from wrist to the farthest fingertip.
_PLAUSIBLE_HAND_M = (0.04, 0.40)


@dataclass(frozen=True)
class HandKeypoints:
    side: str
    joints_m: np.ndarray  # (21, 3)
    moving: bool | None  # None in the older schema


@dataclass(frozen=True)
class ContactPoseGrasp:
    participant: int
    object: str
    intent: str
    hands: tuple[HandKeypoints, ...]  # valid hands only
    has_moving_flags: bool
    source: Path


def _identity_from_path(path: Path) -> dict[str, str] | None:
    match = _FLAT_NAME.match(path.stem) if path.name != "annotations.json" else None
    if match:
        return match.groupdict()
    folder = _FOLDER_NAME.match(path.parent.parent.name) if path.name == "annotations.json" else None
    if folder:
        return {**folder.groupdict(), "object": path.parent.name}
    return None


def read_contactpose_annotation(path: str | Path) -> ContactPoseGrasp:
    """Read one grasp; hands flagged invalid are skipped, a grasp with no valid hand is an error."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not valid JSON ({exc})") from exc
    if not isinstance(data, dict) or not isinstance(data.get("hands"), list):
        raise InputError(f"{path}: no 'hands' list (not a ContactPose annotations.json?)")
    identity = _identity_from_path(path) or {}
    participant = data.get("participant", identity.get("participant"))
    obj = data.get("object", identity.get("object"))
    intent = data.get("instruction", identity.get("intent"))
    if participant is None or obj is None or intent is None:
        raise InputError(
            f"{path}: participant, object and intent are neither in the file nor in its name",
            hint="name it full<participant>_<intent>_<object>.json or keep the ContactPose folder layout",
        )
    if len(data["hands"]) > len(HAND_SIDES):
        raise InputError(f"{path}: {len(data['hands'])} hands, expected at most 2 (left, right)")
    hands = []
    for side, hand in zip(HAND_SIDES, data["hands"], strict=False):
        if not isinstance(hand, dict):
            raise InputError(f"{path}: the {side} hand is a {type(hand).__name__}, expected an object")
        if not _flag(hand, "valid", side, path, default=False):
            continue
        try:
            joints = np.asarray(hand.get("joints"), dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InputError(f"{path}: {side} hand joints are not a 21 x 3 array of numbers ({exc})") from exc
        if joints.shape != (N_KEYPOINTS, 3):
            raise InputError(f"{path}: {side} hand joints have shape {joints.shape}, expected (21, 3)")
        if not np.isfinite(joints).all():
            raise InputError(f"{path}: {side} hand joints contain NaN or infinite values")
        if np.abs(joints).max() > CAPTURE_VOLUME_M:
            raise InputError(
                f"{path}: {side} hand joints reach {np.abs(joints).max():.3g} m from the camera, beyond any "
                f"capture volume ({CAPTURE_VOLUME_M:g} m): a corrupt value"
            )
        span = float(np.max(np.linalg.norm(joints - joints[0], axis=1)))
        if not _PLAUSIBLE_HAND_M[0] <= span <= _PLAUSIBLE_HAND_M[1]:
            raise InputError(
                f"{path}: implausible hand size: {side} fingertips reach {span:.4g} m from the wrist "
                "(ContactPose joints are in metres)"
            )
        moving = _flag(hand, "moving", side, path, default=None)
        hands.append(HandKeypoints(side, joints, moving))
    if not hands:
        raise InputError(f"{path}: no valid hand in this grasp")
    has_moving = all("moving" in hand for hand in data["hands"])
    return ContactPoseGrasp(int(participant), str(obj), str(intent), tuple(hands), has_moving, path)


def _flag(hand: dict, key: str, side: str, path: Path, default: bool | None) -> bool | None:
    """A JSON boolean; the string "false" (which Python reads as true) is refused, not guessed at."""
    value = hand.get(key, default)
    if value is not default and not isinstance(value, bool):
        raise InputError(f"{path}: the {side} hand's '{key}' is {json.dumps(value)}, expected true or false")
    return value


def find_annotation_files(path: str | Path) -> list[Path]:
    """``path`` itself if it is a file, else every ContactPose annotation JSON below it, sorted."""
    path = Path(path)
    if path.is_file():
        return [path]
    files = sorted(p for p in path.rglob("*.json") if p.name == "annotations.json" or _FLAT_NAME.match(p.stem))
    if not files:
        raise InputError(f"{path}: no ContactPose annotation files (full<p>_<intent>_<object>.json) found")
    return files


def read_contactpose_index(path: str | Path) -> pd.DataFrame:
    """``datapoints.json`` ({intent: {object: [participants]}}) as rows (participant, object, intent)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not valid JSON ({exc})") from exc
    layout = "expected {intent: {object: [participant, ...]}} with intents use/handoff"
    if not isinstance(data, dict) or not set(data) <= set(INTENTS):
        raise InputError(f"{path}: {layout}")
    rows = []
    for intent, objects in data.items():
        if not isinstance(objects, dict) or not all(isinstance(p, list) for p in objects.values()):
            raise InputError(f"{path}: '{intent}' is not a mapping of objects to participant lists ({layout})")
        for obj, participants in objects.items():
            bad = [p for p in participants if not (isinstance(p, int) and not isinstance(p, bool) and p > 0)]
            if bad:
                raise InputError(f"{path}: {intent}/{obj}: participant {json.dumps(bad[0])} is not a positive integer")
            rows += [(p, str(obj), intent) for p in participants]
    return pd.DataFrame(rows, columns=["participant", "object", "intent"]).sort_values(
        ["participant", "object", "intent"], ignore_index=True
    )


def write_contactpose_annotation(
    path: str | Path, *, participant: int, obj: str, intent: str, hands: list[dict], with_moving: bool
) -> None:
    """Write one grasp in the ContactPose ``annotations.json`` schema (newer with ``moving`` or older).

    ``hands`` holds two entries, left then right: ``{"valid": bool, "joints": (21, 3) metres,
    "moving": bool}``; invalid hands are written as zeros, as ContactPose does.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out_hands = []
    for hand in hands:
        joints = np.asarray(hand["joints"], dtype=np.float64) if hand["valid"] else np.zeros((N_KEYPOINTS, 3))
        entry = {
            "valid": bool(hand["valid"]),
            "joints": joints.round(7).tolist(),
            "avg_reprojection_errors": [0.0] * N_KEYPOINTS,
        }
        if with_moving:
            entry["moving"] = bool(hand.get("moving", False))
        out_hands.append(entry)
    document = {"hands": out_hands}
    if not with_moving:
        document.update({"participant": participant, "object": obj, "instruction": intent, "frames": []})
    path.write_text(json.dumps(document))


def write_contactpose_index(path: str | Path, grasps: list[tuple[int, str, str]]) -> None:
    """Write a ``datapoints.json`` index ({intent: {object: [participants]}}) for ``grasps``."""
    index: dict[str, dict[str, list[int]]] = {}
    for participant, obj, intent in sorted(grasps):
        index.setdefault(intent, {}).setdefault(obj, []).append(int(participant))
    Path(path).write_text(json.dumps(index))
