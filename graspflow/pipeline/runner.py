"""Run stages from their declarations: order them, check inputs, skip what is current, commit outputs.

The order comes from the declared inputs (``graphlib``): a stage runs after every configured stage
whose tables it reads, and after the stage whose output folder holds a file it reads (ingest reads
the recordings the lab writes). Ties keep the registry's order. Every missing required input is found
before the first stage runs; inputs are hashed before a stage runs and again before its commit, and
a stage whose input changed meanwhile commits nothing.
"""

from __future__ import annotations

import fcntl
import graphlib
import os
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path

import graspflow
from graspflow.errors import ArtifactError, GraspflowError
from graspflow.io.artifacts import Provenance, ensure_writable
from graspflow.io.commit import COMMIT_RECORD, Staging, commit, read_commit
from graspflow.pipeline.contract import (
    FileInput,
    Input,
    Stage,
    StageContext,
    StageFileInput,
    TableInput,
    draw_figures,
    resolve_input,
)
from graspflow.pipeline.reads import declared_reads
from graspflow.pipeline.staleness import input_hashes, why_stale

LOCK_FILE = ".graspflow.lock"

ProgressFactory = Callable[[str, int | None], Callable[[Iterator], Iterator]]


def _no_progress(description: str, total: int | None = None) -> Callable[[Iterator], Iterator]:
    return lambda items: items


@dataclass(frozen=True)
class Execution:
    """What happened to one stage: whether it ran and why, its summary and the tables it wrote."""

    stage: str
    ran: bool
    reason: str
    summary: list[str] = field(default_factory=list)
    rows: dict[str, int] = field(default_factory=dict)
    wall_s: float = 0.0


def _recorded_outputs(paths) -> list[Path]:
    """The outputs listed in the commit records among ``paths``: a stage that declares another's record reads
    what it lists (the report's figures), whose sha256 the record holds."""
    out = []
    for path in paths:
        if Path(path).name == COMMIT_RECORD and Path(path).is_file():
            record = read_commit(Path(path).parent) or {}
            out += [Path(path).parent / relative for relative in record.get("outputs", {})]
    return out


class Pipeline:
    """The registered stages, in registry order."""

    def __init__(self, stages: Sequence[Stage]):
        self.stages: dict[str, Stage] = {}
        for stage in stages:
            if stage.name in self.stages:
                raise ValueError(f"stage {stage.name} is registered twice")
            self.stages[stage.name] = stage

    @property
    def names(self) -> list[str]:
        return list(self.stages)

    def folders(self, config) -> dict[str, Path]:
        """Output folder of every registered stage (configured or not) for this config."""
        return {name: stage.output_dir(config) for name, stage in self.stages.items()}

    def context(self, config, name: str, staging: Staging | None = None, progress=None) -> StageContext:
        """What stage ``name`` sees when it runs on ``config``; without ``staging`` it can read but not write
        (a benchmark calling a stage's parts)."""
        declared = {other: s.writes.tables for other, s in self.stages.items()}
        progress = progress or (lambda description, total=None: lambda items: items)
        order = tuple(self.order(config))
        return StageContext(config, self.stages[name], self.folders(config), staging, progress, declared, order)

    def configured(self, config) -> list[str]:
        """The stages whose section the config has, in the pipeline's order."""
        sections = set(config.sections())
        return [name for name in self.stages if name in sections]

    def inputs(self, name: str, config) -> list[Input]:
        stage = self.stages[name]
        items = list(stage.reads(config))
        for item in items:
            if isinstance(item, TableInput):
                upstream = self.stages.get(item.stage)
                if upstream is None or item.table not in upstream.writes.tables:
                    raise ValueError(f"stage {name} reads {item.stage}/{item.table}, which no stage declares")
            elif isinstance(item, StageFileInput) and item.stage not in self.stages:
                raise ValueError(f"stage {name} reads {item.stage}/{item.relative}, and {item.stage} is no stage")
        return items

    def producer(self, item: Input, config, folders: Mapping[str, Path]) -> str | None:
        """The stage that writes an input: a table's stage, or the stage whose folder holds a file."""
        if isinstance(item, TableInput | StageFileInput):
            return item.stage
        path = Path(item.path)
        for name in self.configured(config):
            if path.is_relative_to(folders[name]):
                return name
        return None

    def order(self, config, names: Sequence[str] | None = None) -> list[str]:
        """The configured stages (or ``names``) in an order that respects their declared inputs."""
        configured = self.configured(config)
        chosen = list(configured if names is None else names)
        folders = self.folders(config)
        graph = graphlib.TopologicalSorter()
        for name in chosen:
            graph.add(name)
            for item in self.inputs(name, config):
                upstream = self.producer(item, config, folders)
                if upstream in chosen and upstream != name:
                    graph.add(name, upstream)
        rank = {name: i for i, name in enumerate(self.stages)}
        ordered: list[str] = []
        try:
            graph.prepare()
        except graphlib.CycleError as exc:
            raise ValueError(f"the stages' inputs form a cycle: {' -> '.join(exc.args[1])}") from exc
        while graph.is_active():
            ready = sorted(graph.get_ready(), key=rank.__getitem__)
            ordered += ready
            graph.done(*ready)
        return ordered

    def upstream_of(self, name: str, config) -> list[str]:
        """``name`` and every configured stage it depends on, directly or not."""
        folders = self.folders(config)
        wanted, stack = {name}, [name]
        while stack:
            for item in self.inputs(stack.pop(), config):
                upstream = self.producer(item, config, folders)
                if upstream is not None and upstream not in wanted and upstream in self.configured(config):
                    wanted.add(upstream)
                    stack.append(upstream)
        # ordered among themselves only: a stage downstream of ``name`` is never asked for its inputs
        return self.order(config, [n for n in self.configured(config) if n in wanted])

    def check_inputs(self, config, plan: Sequence[str]) -> None:
        """Raise one line for the first required input that neither exists nor comes from an earlier stage."""
        folders = self.folders(config)
        for position, name in enumerate(plan):
            for item in self.inputs(name, config):
                if not item.required:
                    continue
                path = resolve_input(item, folders)
                upstream = self.producer(item, config, folders)
                if path.exists() or (upstream in plan[:position]):
                    continue
                if upstream is None:
                    raise ArtifactError(f"{path}: not found (an input of the {name} stage)")
                section = "" if upstream in self.configured(config) else f"; the config has no '{upstream}:' section"
                raise ArtifactError(
                    f"{path}: not found (the {name} stage needs it{section})",
                    hint=f"run the {upstream} stage first",
                )

    def _state(self, name: str, config, folders: Mapping[str, Path]):
        """The stage's input paths and their sha256 now, its config hash, and why it is stale (None: current)."""
        items = (resolve_input(item, folders) for item in self.inputs(name, config))
        paths = {str(path): path for path in items}
        hashes = input_hashes(paths)
        config_sha = config.section_sha256(name)
        code_version = self.stages[name].code_version
        reason = why_stale(folders[name], code_version=code_version, config_sha256=config_sha, inputs=hashes)
        return paths, hashes, config_sha, reason

    def status(self, name: str, config) -> str | None:
        """``None`` if the stage's outputs are current for this config, else why it would run."""
        return self._state(name, config, self.folders(config))[3]

    def execute(
        self,
        name: str,
        config,
        *,
        force: bool = False,
        progress: ProgressFactory = _no_progress,
    ) -> Execution:
        """Run one stage unless it is up to date, and commit all its outputs at once."""
        started = time.perf_counter()
        stage = self.stages[name]
        folders = self.folders(config)
        self.check_inputs(config, [name])
        paths, before, config_sha, reason = self._state(name, config, folders)
        reason = "forced" if force else reason
        folder = folders[name]
        if reason is None:
            return Execution(name, False, "up to date", wall_s=time.perf_counter() - started)
        with folder_lock(folder) if not folder.is_relative_to(config.run_dir) else nullcontext():
            staging = Staging(folder)
            try:
                context = self.context(config, name, staging, progress)
                others = [folders[n] for n in self.configured(config) if n != name and folders[n] != folder]
                with declared_reads(name, others, [*paths.values(), *_recorded_outputs(paths.values())]):
                    result = stage.run(context)
                frames = {table: item.frame for table, item in result.tables.items()}
                for stem, figure in draw_figures(stage, frames):
                    staging.write_figure(f"figures/{stem}.png", figure)
                undeclared = stage.writes.undeclared(list(result.tables), staging.files(), list(stage.figures))
                if undeclared:
                    raise ValueError(f"stage {name} wrote undeclared outputs: {', '.join(undeclared)}")
                changed = [path for path, digest in input_hashes(paths).items() if digest != before[path]]
                if changed:
                    raise ArtifactError(
                        f"{changed[0]}: changed while the {name} stage ran; nothing was written",
                        hint="run the stage again",
                    )
            except BaseException:
                staging.discard()
                raise
            provenance = Provenance(
                stage=name,
                graspflow_version=graspflow.__version__,
                code_version=stage.code_version,
                config_sha256=config_sha,
                inputs={path: digest for path, digest in before.items() if digest is not None},
                outputs=tuple(result.tables),
                seed=config.seed,
            )
            wall_s = time.perf_counter() - started
            commit(staging, result.tables, provenance, result.summary, wall_s=round(wall_s, 3))
        rows = {table: len(item.frame) for table, item in result.tables.items()}
        return Execution(name, True, reason, list(result.summary), rows, wall_s)

    def run(
        self,
        config,
        plan: Sequence[str],
        *,
        force: bool = False,
        progress: ProgressFactory = _no_progress,
        report: Callable[[Execution], None] = lambda _: None,
    ) -> list[Execution]:
        """Run ``plan`` (stage names in order) under the run folder's lock; inputs checked first."""
        self.check_inputs(config, plan)
        done: list[Execution] = []
        with folder_lock(config.run_dir):
            for index, name in enumerate(plan):
                try:
                    execution = self.execute(name, config, force=force, progress=progress)
                except GraspflowError as exc:
                    skipped = plan[index + 1 :]
                    if skipped:
                        exc.message += f" [stage {name} failed; not run: {', '.join(skipped)}]"
                    raise
                done.append(execution)
                report(execution)
        return done


@contextmanager
def folder_lock(folder: Path) -> Iterator[None]:
    """Hold ``folder``'s lock for the block; another process holding it is a one-line error.

    ``flock`` locks are released by the kernel when their process dies, so a killed run never
    leaves a folder locked.
    """
    ensure_writable(folder)
    path = folder / LOCK_FILE
    handle = open(path, "a+")
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "unknown"
            raise ArtifactError(
                f"{folder}: in use by another graspflow run (pid {holder}); nothing was run",
                hint="wait for it to finish, or give this run another run_dir",
            ) from None
        handle.seek(0)
        handle.truncate()
        handle.write(str(os.getpid()))
        handle.flush()
        yield
    finally:
        handle.close()


__all__ = ["Execution", "FileInput", "Pipeline", "TableInput", "folder_lock"]
