"""The layout of a C3D file, checked before ezc3d reads it.

ezc3d trusts the counts and offsets a file states: on a file cut inside its parameter section, or with a
parameter whose dimensions run past the section's end, it reads beyond its buffers and can kill the
process. So the header, every parameter entry and the size of the data block are checked against the
file's length first, as the C3D User Guide (C3D.org, 2008, chapters 2-3) lays them out:

- header, block 1: byte 1 the first parameter block, byte 2 the key 0x50, 16-bit words: 2 points,
  3 analog values per frame, 4-5 first and last frame, 7-8 the scale factor (float; negative: float
  data), 9 the first data block;
- parameter section: byte 3 its number of 512-byte blocks, byte 4 the processor (84 Intel, 85 DEC,
  86 MIPS: byte order); then entries, each: name length (signed), group or parameter id (signed),
  the name, a 16-bit offset to the next entry, and for a parameter its type (-1 char, 1 byte, 2 int16,
  4 float), dimension count, dimensions and data, then a description.
"""

from __future__ import annotations

import struct
from pathlib import Path

from graspflow.errors import InputError

BLOCK = 512
PARAMETER_KEY = 0x50
PROCESSORS = {84: "<", 85: "<", 86: ">"}  # Intel and DEC are little-endian, MIPS big-endian
TYPE_SIZES = {-1: 1, 1: 1, 2: 2, 4: 4}


def check_c3d_layout(path: Path) -> int | None:
    """The frame count the header declares (None when its 16-bit field saturates, past 65535 frames), or a
    one-line InputError if the file's header, parameters or data do not fit in the file. Reads the header
    and the parameter section only (the data block's size comes from the file's length)."""
    size = path.stat().st_size
    with open(path, "rb") as stream:
        data = stream.read(BLOCK)
        if len(data) < BLOCK:
            raise InputError(f"{path}: not a C3D file or truncated ({size} bytes, less than a C3D header)")
        stream.seek(0)
        data = stream.read(max(0, data[0] - 1 + 255) * BLOCK + 4)  # the parameter section at its largest
    first_block = data[0]
    if data[1] != PARAMETER_KEY or first_block < 2:
        raise InputError(f"{path}: not a C3D file or truncated (its header does not point to a parameter section)")
    start = (first_block - 1) * BLOCK
    if size < start + 4:
        raise InputError(f"{path}: truncated C3D file: it ends before its parameter section")
    n_blocks, processor = data[start + 2], data[start + 3]
    if processor not in PROCESSORS:
        raise InputError(f"{path}: not a C3D file (parameter section processor type {processor}, expected 84-86)")
    order = PROCESSORS[processor]
    end = start + n_blocks * BLOCK
    if n_blocks == 0 or size < end:
        raise InputError(f"{path}: truncated C3D file: its {n_blocks} parameter blocks do not fit in the file")
    _check_parameters(path, data, start + 4, end, order)
    points, analog, first, last = struct.unpack(order + "HHHH", data[2:10])
    (data_block,) = struct.unpack(order + "H", data[16:18])
    if data_block < first_block + n_blocks:
        raise InputError(f"{path}: not a C3D file (its data block {data_block} lies inside its parameter section)")
    if last == 0xFFFF:  # more than 65535 frames: the header cannot say how many
        return None
    frames = max(0, last - first + 1)
    if size <= (data_block - 1) * BLOCK:
        raise InputError(f"{path}: the C3D file has zero frames (it ends where its data would begin)")
    needed = (data_block - 1) * BLOCK + frames * (4 * points + analog) * _value_size(data, processor)
    if size < needed:
        raise InputError(
            f"{path}: truncated C3D file: the header declares {frames} frames of {points} points, "
            f"which need {needed} bytes; the file has {size}"
        )
    return frames


def _value_size(data: bytes, processor: int) -> int:
    """4 bytes per value when the header's scale factor (words 7-8) is negative (float data), else 2. The
    sign bit is the float's last byte in Intel order, its first in MIPS order, its second in DEC's."""
    sign_byte = {84: 15, 85: 13, 86: 12}[processor]
    return 4 if data[sign_byte] & 0x80 else 2


def _check_parameters(path: Path, data: bytes, at: int, end: int, order: str) -> None:
    """Walk the parameter entries: each must lie inside the section and end before the next begins, and
    each parameter must belong to a group the section defines."""
    groups: set[int] = set()
    parameters: dict[int, str] = {}
    while at + 2 <= end:
        name_length = abs(struct.unpack("b", data[at : at + 1])[0])
        if name_length == 0:
            break
        entry_id = struct.unpack("b", data[at + 1 : at + 2])[0]
        offset_at = at + 2 + name_length
        if offset_at + 2 > end or entry_id == 0:
            raise InputError(f"{path}: corrupt C3D parameter section: an entry at byte {at} is cut or has no group")
        name = data[at + 2 : offset_at].decode("latin-1")
        (offset,) = struct.unpack(order + "H", data[offset_at : offset_at + 2])
        next_entry = offset_at + offset if offset else end
        body = offset_at + 2
        if entry_id < 0:
            groups.add(-entry_id)
            content_end = body + 1 + (data[body] if body < end else 0)  # description length, description
        else:  # a parameter: type, dimensions, data, description
            parameters.setdefault(entry_id, name)
            kind = struct.unpack("b", data[body : body + 1])[0] if body < end else 0
            if kind not in TYPE_SIZES:
                raise InputError(f"{path}: corrupt C3D parameter {name!r}: unknown data type {kind}")
            n_dims = data[body + 1] if body + 1 < end else 0
            size = TYPE_SIZES[kind]
            for dim in data[body + 2 : body + 2 + n_dims]:
                size *= dim
            description = body + 2 + n_dims + size
            content_end = description + 1 + (data[description] if description < end else 0)
        if content_end > min(next_entry, end):
            raise InputError(f"{path}: corrupt C3D parameter {name!r}: its content runs past the entry's end")
        if not offset:
            break
        at = next_entry
    orphans = sorted(set(parameters) - groups)
    if orphans:
        raise InputError(
            f"{path}: corrupt C3D parameter section: parameter {parameters[orphans[0]]!r} belongs to no group"
        )
