"""Marker layouts: YAML data naming each marker's segment, initial offset and skin joint."""

from __future__ import annotations

import difflib
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

from graspflow.errors import ConfigError
from graspflow.hand.model import SEGMENTS, PointLayout, human_tree

BUILT_IN = ("lab27", "dfki_qualisys13")


def load_layout(name_or_path: str | Path) -> tuple[PointLayout, str]:
    """A built-in layout by name, or a layout YAML file. Returns the layout and its root segment."""
    text_source = str(name_or_path)
    if text_source in BUILT_IN:
        text = resources.files("graspflow.hand").joinpath("layouts", f"{text_source}.yaml").read_text()
    else:
        path = Path(name_or_path)
        if not path.is_file():
            raise ConfigError(f"{path}: marker layout not found", hint=f"built-in layouts: {', '.join(BUILT_IN)}")
        text = path.read_text()
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{text_source}: marker layout is not valid YAML ({exc})") from exc
    markers = doc.get("markers") if isinstance(doc, dict) else None
    if not markers:
        raise ConfigError(f"{text_source}: marker layout has no 'markers' list")
    names, segments, offsets, sta = [], [], [], []
    for k, m in enumerate(markers):
        where = f"{text_source}: markers[{k}]"
        unknown = set(m) - {"name", "segment", "offset", "sta_joint"}
        if unknown:
            raise ConfigError(f"{where}: unknown key '{sorted(unknown)[0]}'")
        segment = m.get("segment")
        if segment not in SEGMENTS:
            close = difflib.get_close_matches(str(segment), SEGMENTS, n=1)
            raise ConfigError(
                f"{where}: unknown segment '{segment}'",
                hint=f"did you mean '{close[0]}'?" if close else f"segments: {', '.join(SEGMENTS)}",
            )
        joint = m.get("sta_joint")
        if joint is not None and joint not in human_tree().joints:
            raise ConfigError(f"{where}: unknown sta_joint '{joint}'")
        offset = np.asarray(m.get("offset", [0, 0, 0]), dtype=float)
        if offset.shape != (3,):
            raise ConfigError(f"{where}: offset must be [x, y, z] in metres")
        names.append(str(m["name"]))
        segments.append(segment)
        offsets.append(offset)
        sta.append(joint)
    if len(set(names)) != len(names):
        raise ConfigError(f"{text_source}: marker names repeat")
    root = doc.get("root", "forearm")
    if root not in ("forearm", "palm"):
        raise ConfigError(f"{text_source}: root must be forearm or palm, got {root!r}")
    rigid = tuple(s in ("forearm", "palm") for s in segments)  # together they fix the palm pose
    layout = PointLayout(
        str(doc.get("name", text_source)), tuple(names), tuple(segments), np.array(offsets), tuple(sta), rigid
    )
    return layout, root
