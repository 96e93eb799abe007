"""Content hashes for provenance and staleness checks."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

_CHUNK = 1 << 20
# (resolved path, size, mtime_ns) -> sha256: a file is hashed once per process unless it changes.
_FILE_HASHES: dict[tuple[str, int, int], str] = {}


def sha256_file(path: str | Path) -> str:
    """sha256 of a file's bytes, read in 1 MiB chunks so large recordings stay out of memory."""
    path = Path(path)
    stat = os.stat(path)
    key = (str(path.resolve()), stat.st_size, stat.st_mtime_ns)
    cached = _FILE_HASHES.get(key)
    if cached is not None:
        return cached
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        while chunk := stream.read(_CHUNK):
            digest.update(chunk)
    _FILE_HASHES[key] = digest.hexdigest()
    return _FILE_HASHES[key]


def sha256_tree(path: str | Path) -> str:
    """sha256 of a folder as a whole: of each file's path relative to it and its sha256, in sorted order."""
    root = Path(path)
    digest = hashlib.sha256()
    for file in sorted(p for p in root.rglob("*") if p.is_file()):
        digest.update(f"{file.relative_to(root).as_posix()}\0{sha256_file(file)}\n".encode())
    return digest.hexdigest()


def sha256_path(path: str | Path) -> str:
    """:func:`sha256_file` of a file, :func:`sha256_tree` of a folder."""
    return sha256_tree(path) if Path(path).is_dir() else sha256_file(path)


def canonical_json(value: Any) -> str:
    """JSON with sorted keys and no whitespace: equal values give equal text, whatever the YAML layout."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=True, default=str)


def sha256_value(value: Any) -> str:
    """sha256 of a JSON-able value in canonical form (used for validated config sections)."""
    return hashlib.sha256(canonical_json(value).encode()).hexdigest()
