"""A stage written the way a new stage is: one module that builds a ``Stage``.

It counts the frames of each ingested trial, draws them as bars and writes a text file. Knobs in its
config section make it slow or change its input while it runs; a flag file kills it while it draws.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pandas as pd

from graspflow.config.loading import load_config, root_model
from graspflow.config.types import StrictModel
from graspflow.ingest.config import IngestConfig
from graspflow.io.artifacts import Column, Table
from graspflow.pipeline.contract import Outputs, Stage, StageContext, StageResult, TableInput, drawn_from
from graspflow.pipeline.runner import Pipeline
from graspflow.plotting import pyplot
from stages import ingest


class ToyConfig(StrictModel):
    scale: int = 1
    hold_until: str | None = None  # run waits until this file exists (a slow stage)
    touch_input: bool = False  # rewrite ingest's trials while running (an input changing under the stage)


def reads(config) -> list[TableInput]:
    return [TableInput("ingest", "trials")]


def run(ctx: StageContext) -> StageResult:
    cfg = ctx.section
    trials = ctx.read("ingest", "trials")
    if cfg.hold_until:
        Path(cfg.hold_until).with_suffix(".started").touch()
        while not Path(cfg.hold_until).exists():
            time.sleep(0.02)
    if cfg.touch_input:
        path = ctx.folders["ingest"] / "trials.parquet"
        path.write_bytes(path.read_bytes() + b"\0")
    counts = pd.DataFrame({"trial": trials["trial"], "frames": trials["n_frames"] * cfg.scale})
    tables = {"counts": Table(counts, {"frames": Column("", "frames of the trial times scale")})}
    ctx.output_path("notes/scale.txt").write_text(f"{cfg.scale}\n")
    return StageResult(tables, [f"{len(counts)} trials"])


def bars(counts: pd.DataFrame):
    if TOY_DIES_WHILE_DRAWING.exists():
        os.kill(os.getpid(), 9)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.bar(counts["trial"], counts["frames"])
    return fig


# The figure function sees tables only; the test that kills the stage while drawing leaves this flag.
TOY_DIES_WHILE_DRAWING = Path(os.environ.get("GRASPFLOW_TOY_FLAG", "/nonexistent")) / "die"

STAGE = Stage(
    name="toy",
    code_version="1",
    section=ToyConfig,
    reads=reads,
    writes=Outputs(tables=("counts",), files=("notes/*.txt",)),
    run=run,
    figures={"bars": drawn_from("counts")(bars)},
    help="Count the frames of each trial.",
)

# The registry of a project with this stage: listed before ingest, ordered after it by its input.
PIPELINE = Pipeline((STAGE, ingest.STAGE))
Config = root_model({"toy": ToyConfig, "ingest": IngestConfig})


def run_all(config_path: str | Path) -> list:
    config = load_config(config_path, Config)
    return PIPELINE.run(config, PIPELINE.order(config))


if __name__ == "__main__":
    import sys

    for execution in run_all(sys.argv[1]):
        print(execution.stage, "ran" if execution.ran else "up to date", flush=True)
