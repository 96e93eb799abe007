"""Load a YAML config into the validated root model, turning every problem into one line.

The root model is assembled from the stage registry (:func:`root_model`): each stage contributes
its section, so this module imports no stage's config.
"""

from __future__ import annotations

import difflib
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml
from pydantic import Field, ValidationError, create_model

from graspflow.config.types import ResolvedPath, StrictModel
from graspflow.config.yaml_text import YamlRefused, load_yaml
from graspflow.errors import ConfigError
from graspflow.io.hashing import sha256_value


class RootConfig(StrictModel):
    """What every config file has besides the stage sections."""

    run_dir: ResolvedPath | None = Field(None, description="default: runs/<config file stem>")
    seed: int = Field(0, ge=0, description="seed of every random generator in the run")

    # Set by load_config, not by the YAML file.
    source_file: Path | None = Field(None, exclude=True)

    def sections(self) -> list[str]:
        """The stage sections this config has, in the order the stages are registered."""
        names = [name for name in type(self).model_fields if name not in RootConfig.model_fields]
        return [name for name in names if getattr(self, name) is not None]

    def section_sha256(self, section: str) -> str:
        """sha256 of one validated section in canonical form (defaults filled in, paths resolved)."""
        value = getattr(self, section)
        dumped = None if value is None else value.model_dump(mode="json")
        return sha256_value({"section": section, "seed": self.seed, "value": dumped})


def root_model(sections: Mapping[str, type[StrictModel]]) -> type[RootConfig]:
    """The root config model with one optional section per stage, in the given order."""
    fields = {name: (model | None, None) for name, model in sections.items()}
    return create_model("GraspflowConfig", __base__=RootConfig, **fields)


def load_config(
    path: str | Path,
    model: type[RootConfig],
    *,
    cwd: Path | None = None,
) -> RootConfig:
    """Read and validate a config file; any problem raises :class:`ConfigError` with one line."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: config file not found")
    try:
        raw = load_yaml(path.read_text())
    except YamlRefused as exc:
        where = f"line {exc.line}: " if exc.line is not None else ""
        raise ConfigError(f"{path}: {where}{exc.problem}") from None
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
    if "source_file" in raw:
        raise ConfigError(f"{path}: source_file: unknown key 'source_file'")
    try:
        config = model.model_validate(raw, context={"base_dir": path.parent.resolve()})
    except ValidationError as exc:
        raise _one_line(path, exc, model) from None
    run_dir = config.run_dir or ((cwd or Path.cwd()) / "runs" / path.stem)
    return config.model_copy(update={"run_dir": run_dir, "source_file": path.resolve()})


def _one_line(path: Path, exc: ValidationError, model: type[RootConfig]) -> ConfigError:
    errors = exc.errors(include_url=False)
    # A misspelt key also makes the real key "missing": report the misspelling, it is the cause.
    errors.sort(key=lambda e: e["type"] != "extra_forbidden")
    first = errors[0]
    loc = _format_loc(first["loc"], _union_tags(model))
    hint = None
    if first["type"] == "extra_forbidden":
        key = str(first["loc"][-1])
        message = f"unknown key '{key}'"
        close = difflib.get_close_matches(key, sorted(_all_field_names(model)), n=1, cutoff=0.6)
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


def _format_loc(loc: tuple[Any, ...], union_tags: frozenset[str]) -> str:
    text = ""
    for i, item in enumerate(loc):
        if isinstance(item, int):
            text += f"[{item}]"
        elif i > 0 and item in union_tags:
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


def _union_tags(model: type[StrictModel]) -> frozenset[str]:
    """The ``kind`` values of every tagged-union member: pydantic puts them in error locations."""
    tags: set[str] = set()
    stack, seen = [model], set()
    while stack:
        item = stack.pop()
        if item in seen:
            continue
        seen.add(item)
        kind = item.model_fields.get("kind")
        if kind is not None and typing.get_origin(kind.annotation) is typing.Literal:
            tags.update(str(v) for v in typing.get_args(kind.annotation))
        for info in item.model_fields.values():
            stack.extend(_models_in(info.annotation))
    return frozenset(tags)


def _models_in(annotation: Any) -> list[type[StrictModel]]:
    found: list[type[StrictModel]] = []
    stack = [annotation]
    while stack:
        item = stack.pop()
        if isinstance(item, type) and issubclass(item, StrictModel):
            found.append(item)
        stack.extend(typing.get_args(item))
    return found
