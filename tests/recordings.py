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


def write_c3d_bytes(path, labels, xyz_mm: np.ndarray, rate: float, analog_scales: int = 2) -> None:
    """A float C3D file (Intel order) written byte by byte after the C3D User Guide. Its ANALOG group uses
    two channels (one sample per frame) and gives ``analog_scales`` ANALOG:SCALE and ANALOG:OFFSET values:
    fewer than two contradict ANALOG:USED, as py-c3d 0.6.0 writes them (none)."""
    import struct

    n_frames, n_points, _ = xyz_mm.shape
    width = max(len(label) for label in labels)

    def parameter(group: int, name: str, kind: int, dims: list[int], data: bytes) -> bytes:
        body = struct.pack("<bB", kind, len(dims)) + bytes(dims) + data + b"\x00"  # no description
        return struct.pack("<bb", len(name), group) + name.encode() + struct.pack("<H", 2 + len(body)) + body

    def group(number: int, name: str) -> bytes:
        return struct.pack("<bb", len(name), -number) + name.encode() + struct.pack("<H", 3) + b"\x00"

    def floats(values) -> bytes:
        return struct.pack(f"<{len(values)}f", *values)

    entries = [
        group(1, "POINT"),
        parameter(1, "USED", 2, [], struct.pack("<h", n_points)),
        parameter(1, "SCALE", 4, [], floats([-1.0])),
        parameter(1, "RATE", 4, [], floats([rate])),
        parameter(1, "DATA_START", 2, [], struct.pack("<h", 3)),
        parameter(1, "FRAMES", 2, [], struct.pack("<h", n_frames)),
        parameter(1, "UNITS", -1, [2], b"mm"),
        parameter(1, "LABELS", -1, [width, n_points], b"".join(label.ljust(width).encode() for label in labels)),
        group(2, "ANALOG"),
        parameter(2, "USED", 2, [], struct.pack("<h", 2)),
        parameter(2, "RATE", 4, [], floats([rate])),
        parameter(2, "GEN_SCALE", 4, [], floats([1.0])),
        parameter(2, "LABELS", -1, [2, 2], b"a1a2"),
    ]
    entries += [
        parameter(2, "SCALE", 4, [analog_scales], floats([1.0] * analog_scales)),
        parameter(2, "OFFSET", 2, [analog_scales], struct.pack(f"<{analog_scales}h", *[0] * analog_scales)),
    ]
    section = b"\x01\x50\x01\x54" + b"".join(entries) + b"\x00\x00"
    header = bytearray(512)
    header[0:2] = b"\x02\x50"
    struct.pack_into("<HHHHH", header, 2, n_points, 2, 1, n_frames, 0)
    struct.pack_into("<fHHf", header, 12, -1.0, 3, 1, rate)
    frames = b"".join(
        floats([*np.column_stack([xyz_mm[f], np.zeros(n_points)]).ravel(), 0.0, 0.0]) for f in range(n_frames)
    )
    path.write_bytes(bytes(header) + section.ljust(512, b"\x00") + frames)
