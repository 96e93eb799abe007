"""Is a stage up to date? Compare what its artifacts record with what it would run on now.

Checks go cheapest first, as ``dvc status`` does: the artifacts exist and belong to one commit, the
stage's code version, the sha256 of its validated config section, the set of its inputs, and last
the content hash of each input (hashes are cached per process by size and mtime).
"""

from __future__ import annotations

from pathlib import Path

from graspflow.errors import ArtifactError
from graspflow.io.artifacts import PARQUET_SUFFIX, read_provenance
from graspflow.io.hashing import sha256_file


def why_stale(
    stage_dir: Path,
    *,
    code_version: str,
    config_sha256: str,
    input_files: list[Path],
) -> str | None:
    """``None`` if the artifacts in ``stage_dir`` are current, else the reason the stage must run."""
    artifacts = sorted(stage_dir.glob(f"*{PARQUET_SUFFIX}")) if stage_dir.is_dir() else []
    if not artifacts:
        return "no artifacts yet"
    records = {}
    for path in artifacts:
        try:
            records[path.stem] = read_provenance(path)
        except ArtifactError:
            return f"{path.name} is unreadable"
    reference = next(iter(records.values()))
    outputs = reference.get("outputs")
    if not outputs:
        return f"{artifacts[0].name} carries no graspflow provenance"
    missing = [name for name in outputs if name not in records]
    if missing:
        return f"artifact {missing[0]}{PARQUET_SUFFIX} is missing"
    signature = ("code_version", "config_sha256", "inputs", "outputs")
    if any(tuple(records[n].get(k) for k in signature) != tuple(reference.get(k) for k in signature) for n in outputs):
        return "its artifacts come from different runs"
    if reference.get("code_version") != code_version:
        return f"stage code changed (version {reference.get('code_version')} -> {code_version})"
    if reference.get("config_sha256") != config_sha256:
        return "its config section changed"
    recorded: dict[str, str] = reference.get("inputs", {})
    current = {str(p) for p in input_files}
    added, removed = sorted(current - set(recorded)), sorted(set(recorded) - current)
    if added:
        return f"new input {added[0]}"
    if removed:
        return f"input {removed[0]} no longer used"
    for name, digest in recorded.items():
        path = Path(name)
        if not path.is_file():
            return f"input {name} is gone"
        if sha256_file(path) != digest:
            return f"input {name} changed"
    return None
