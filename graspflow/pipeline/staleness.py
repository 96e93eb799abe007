"""Is a stage up to date? Compare its commit record with what it would run on now.

Checks go cheapest first, as ``dvc status`` does: a commit record exists, the stage's code version,
the sha256 of its validated config section, the set of its inputs and their content hashes, then
every output (tables, figures, files) is still there with the bytes it was committed with. File
hashes are cached per process by size and mtime, so a second check costs little.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from graspflow.errors import ArtifactError
from graspflow.io.commit import COMMIT_RECORD, read_commit
from graspflow.io.hashing import sha256_file, sha256_path


def why_stale(
    stage_dir: Path,
    *,
    code_version: str,
    config_sha256: str,
    inputs: Mapping[str, str | None],
) -> str | None:
    """``None`` if the outputs in ``stage_dir`` are current, else the reason the stage must run.

    ``inputs`` maps every declared input to its sha256 now, ``None`` for an optional input that is absent.
    """
    try:
        record = read_commit(stage_dir)
    except ArtifactError:
        return f"{COMMIT_RECORD} is unreadable"
    if record is None:
        return "no artifacts yet"
    if record.get("code_version") != code_version:
        return f"stage code changed (version {record.get('code_version')} -> {code_version})"
    if record.get("config_sha256") != config_sha256:
        return "its config section changed"
    recorded: dict[str, str] = record.get("inputs", {})
    current = {name: digest for name, digest in inputs.items() if digest is not None}
    added, removed = sorted(set(current) - set(recorded)), sorted(set(recorded) - set(current))
    if added:
        return f"new input {added[0]}"
    if removed:
        return f"input {removed[0]} {'is gone' if removed[0] in inputs else 'no longer used'}"
    for name, digest in recorded.items():
        if current[name] != digest:
            return f"input {name} changed"
    for relative, digest in record.get("outputs", {}).items():
        path = stage_dir / relative
        if not path.is_file():
            kind = "artifact" if relative.endswith(".parquet") and "/" not in relative else "output"
            return f"{kind} {relative} is missing"
        if sha256_file(path) != digest:
            return f"output {relative} changed since it was written"
    return None


def input_hashes(paths: Mapping[str, Path]) -> dict[str, str | None]:
    """sha256 of each input that exists, a file or a folder as a whole (``None`` for those that do not)."""
    return {name: sha256_path(path) if path.exists() else None for name, path in paths.items()}
