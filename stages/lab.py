"""graspflow lab: generate the virtual lab's recordings (the embedded default data)."""

from __future__ import annotations

from pathlib import Path

from graspflow.config.loading import GraspflowConfig, load_config
from graspflow.errors import GraspflowError
from graspflow.lab.build import generate_lab, lab_is_current
from stages.common import console


def run_lab(config: GraspflowConfig, *, force: bool, quiet: bool) -> tuple[bool, str]:
    """Generate the lab data of a loaded config unless it is current. Returns (ran, reason)."""
    if config.lab is None:
        raise GraspflowError(f"{config.source_file}: no 'lab:' section, nothing for graspflow lab to do")
    reason = "forced" if force else lab_is_current(config.lab, config.seed)
    if reason is None:
        return False, "up to date"
    generate_lab(config.lab, config.seed, log=(lambda _: None) if quiet else (lambda line: console.print(f"  {line}")))
    return True, reason


def ensure_lab_before_loading(config_path: Path, *, force: bool, quiet: bool) -> tuple[bool, str] | None:
    """Generate the lab data a config's ingest sources point at, before the full config is validated.

    The sources name files the lab writes; validating them first would fail on a fresh machine. So
    only ``seed`` and ``lab`` are validated here. Returns None when the config has no lab section.
    """
    config = load_config(config_path, only=("seed", "lab"))
    if config.lab is None:
        return None
    return run_lab(config, force=force, quiet=quiet)
