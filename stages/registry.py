"""The pipeline's stages. Adding a stage: one module that builds a ``Stage``, one entry here.

The order of this tuple breaks ties only; the runner orders stages by their declared inputs.
"""

from __future__ import annotations

from pathlib import Path

from graspflow.config.loading import RootConfig, load_config, root_model
from graspflow.pipeline.runner import Pipeline
from stages import decompose, fit, ingest, lab, map, report, simulate, taxonomy

STAGES = (
    lab.STAGE,
    ingest.STAGE,
    fit.STAGE,
    decompose.STAGE,
    taxonomy.STAGE,
    map.STAGE,
    simulate.STAGE,
    report.STAGE,
)
PLANNED: tuple[str, ...] = ()  # stages of the design not built yet

PIPELINE = Pipeline(STAGES)
Config = root_model({stage.name: stage.section for stage in STAGES})


def load(path: str | Path, **options) -> RootConfig:
    """Read and validate a config file against the registered stages' sections."""
    return load_config(path, Config, **options)
