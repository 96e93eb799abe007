"""Load a YAML config into the validated root model, turning every problem into one line."""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any

import yaml
from pydantic import Field, ValidationError

from graspflow.config.types import ResolvedPath, StrictModel
from graspflow.decompose.config import DecomposeConfig
from graspflow.errors import ConfigError
from graspflow.fit.config import FitConfig
from graspflow.ingest.config import SEGMENTATION_KINDS, SOURCE_KINDS, IngestConfig
from graspflow.io.hashing import sha256_value
from graspflow.lab.config import LabConfig
from graspflow.taxonomy.config import TaxonomyConfig

_UNION_TAGS = frozenset(SOURCE_KINDS) | frozenset(SEGMENTATION_KINDS) | {"joblib", "dask"}


class GraspflowConfig(StrictModel):
    """The root of a graspflow config file."""

    run_dir: ResolvedPath | None = Field(None, description="default: runs/<config file stem>")
    seed: int = Field(0, ge=0, description="seed of every random generator in the run")
    lab: LabConfig | None = Field(None, description="the virtual lab that generates the default data")
    ingest: IngestConfig | None = None
    fit: FitConfig | None = None
    decompose: DecomposeConfig | None = None
    taxonomy: TaxonomyConfig | None = None

    # Set by load_config, not by the YAML file.
    source_file: Path | None = Field(None, exclude=True)

    def section_sha256(self, section: str) -> str:
        """sha256 of one validated section in canonical form (defaults filled in, paths resolved)."""
        value = getattr(self, section)
        dumped = None if value is None else value.model_dump(mode="json")
        return sha256_value({"section": section, "seed": self.seed, "value": dumped})

    def stage_dir(self, stage: str) -> Path:
        assert self.run_dir is not None
        return self.run_dir / stage


def load_config(path: str | Path, *, cwd: Path | None = None, only: tuple[str, ...] | None = None) -> GraspflowConfig:
    """Read and validate a config file; any problem raises :class:`ConfigError` with one line.

    ``only`` validates just those top-level keys (the others are ignored), e.g. ``("seed", "lab")``
    to generate the lab data before the sources that point into it exist.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: config file not found")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(f"{path}: {where}not valid YAML ({problem})") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read config ({exc})") from exc
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: the top level must be a mapping of sections, got {type(raw).__name__}")
    if only is not None:
        raw = {key: value for key, value in raw.items() if key in only}
    if "source_file" in raw:
        raise ConfigError(f"{path}: source_file: unknown key 'source_file'")
    try:
        config = GraspflowConfig.model_validate(raw, context={"base_dir": path.parent.resolve()})
    except ValidationError as exc:
        raise _one_line(path, exc) from None
    run_dir = config.run_dir or ((cwd or Path.cwd()) / "runs" / path.stem)
    return config.model_copy(update={"run_dir": run_dir, "source_file": path.resolve()})


def _one_line(path: Path, exc: ValidationError) -> ConfigError:
    errors = exc.errors(include_url=False)
    # A misspelt key also makes the real key "missing": report the misspelling, it is the cause.
    errors.sort(key=lambda e: e["type"] != "extra_forbidden")
    first = errors[0]
    loc = _format_loc(first["loc"])
    hint = None
    if first["type"] == "extra_forbidden":
        key = str(first["loc"][-1])
        message = f"unknown key '{key}'"
        close = difflib.get_close_matches(key, sorted(_all_field_names(GraspflowConfig)), n=1, cutoff=0.6)
        if close:
            hint = f"did you mean '{close[0]}'?"
    elif first["type"] == "missing":
        message = "required key is missing"
    else:
        message = first["msg"].removeprefix("Value error, ")
        if first["type"] not in ("value_error", "union_tag_invalid", "union_tag_not_found"):
            message += f", got {_short(first.get('input'))}"
    others = [e for e in errors[1:] if not (first["type"] == "extra_forbidden" and e["type"] == "missing")]
    more = f" (+{len(others)} more problems)" if others else ""
    where = f"{loc}: " if loc else ""
    return ConfigError(f"{path}: {where}{message}{more}", hint=hint)


def _format_loc(loc: tuple[Any, ...]) -> str:
    text = ""
    for i, item in enumerate(loc):
        if isinstance(item, int):
            text += f"[{item}]"
        elif i > 0 and item in _UNION_TAGS:
            continue  # the discriminator tag pydantic inserts for a tagged union member
        else:
            text += ("." if text else "") + str(item)
    return text


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _all_field_names(model: type[StrictModel], seen: set[type] | None = None) -> set[str]:
    """Every key any config model accepts, for 'did you mean' hints."""
    seen = seen if seen is not None else set()
    if model in seen:
        return set()
    seen.add(model)
    names = set(model.model_fields)
    for info in model.model_fields.values():
        for sub in _models_in(info.annotation):
            names |= _all_field_names(sub, seen)
    return names


def _models_in(annotation: Any) -> list[type[StrictModel]]:
    import typing

    found: list[type[StrictModel]] = []
    stack = [annotation]
    while stack:
        item = stack.pop()
        if isinstance(item, type) and issubclass(item, StrictModel):
            found.append(item)
        stack.extend(typing.get_args(item))
    return found
