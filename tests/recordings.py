"""Small, valid recordings in the formats graspflow reads, written as their tools write them."""

from __future__ import annotations

import numpy as np


def write_mot(path, names, values, in_degrees="yes"):
    lines = ["Coordinates", "version=1", f"nRows={len(values)}", f"nColumns={len(names)}", f"inDegrees={in_degrees}"]
    lines += ["", "Units are S.I. units (second, meters, Newtons, ...)", "endheader", "\t".join(names)]
    lines += ["\t".join(f"{v:.10f}" for v in row) for row in values]
    path.write_text("\n".join(lines) + "\n")


def write_trc(path, names, xyz_mm, rate, hidden):
    n = len(xyz_mm)
    lines = [
        f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
        f"{rate:g}\t{rate:g}\t{n}\t{len(names)}\tmm\t{rate:g}\t1\t{n}",
        "Frame#\tTime\t" + "\t\t\t".join(names) + "\t\t",
        "\t\t" + "\t".join(f"X{k + 1}\tY{k + 1}\tZ{k + 1}" for k in range(len(names))),
        "",
    ]
    for f in range(n):
        fields = [str(f + 1), f"{f / rate:.6f}"]
        for m in range(len(names)):
            fields += [""] * 3 if hidden[f, m] else [f"{v:.6f}" for v in xyz_mm[f, m]]
        lines.append("\t".join(fields))
    path.write_text("\n".join(lines) + "\n")


def write_bvh(path, frames: np.ndarray, frame_time: float):
    """A hand skeleton as glove suits write it: a root with 6 channels, an index finger with 3 rotations each."""
    text = """HIERARCHY
ROOT RightHand
{
  OFFSET 0.0 0.0 0.0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT RightHandIndex1
  {
    OFFSET 0.0 9.5 0.0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT RightHandIndex2
    {
      OFFSET 0.0 4.0 0.0
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 0.0 2.5 0.0
      }
    }
  }
}
MOTION
"""
    text += f"Frames: {len(frames)}\nFrame Time: {frame_time}\n"
    text += "\n".join(" ".join(f"{v:.9f}" for v in row) for row in frames) + "\n"
    path.write_text(text)
