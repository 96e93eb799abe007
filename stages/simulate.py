"""grasp-simulate: robot hands grasp, lift and hold objects in MuJoCo; each grasp graded (seed 002 Table I)."""

from __future__ import annotations

from graspflow.io.artifacts import Column, Table
from graspflow.pipeline.contract import FileInput, Input, Outputs, Stage, StageContext, StageResult, TableInput
from graspflow.robot.hand import load_hand
from graspflow.robot.registry import hand_spec, locate_model
from graspflow.sim.config import SimulateConfig
from graspflow.sim.figures import FIGURES
from graspflow.sim.run import grasp_grid
from stages.common import single_stage_app


def _menagerie_root(config):
    cfg = config.simulate
    return cfg.menagerie_root or (config.map.menagerie_root if config.map is not None else None)


def reads(config) -> list[Input]:
    cfg = config.simulate
    items: list[Input] = []
    if "policy" in cfg.modes:
        items.append(TableInput("map", "robot_policies"))
    root = _menagerie_root(config)
    files = [locate_model(hand_spec(h), path=cfg.models.get(h), menagerie_root=root) for h in cfg.hands]
    return items + [FileInput(f) for f in files if f is not None]


def run(ctx: StageContext) -> StageResult:
    cfg: SimulateConfig = ctx.section
    cfg.object_specs()  # bad objects fail before any hand is loaded
    root = _menagerie_root(ctx.config)
    hands = {name: load_hand(name, path=cfg.models.get(name), menagerie_root=root) for name in cfg.hands}
    policies = ctx.read("map", "robot_policies") if "policy" in cfg.modes else None
    grasps = grasp_grid(hands, cfg, policies, ctx.progress)
    summary = [f"{len(grasps)} trials: {', '.join(cfg.hands)} x {len(cfg.objects)} objects"]
    for hand, frame in grasps.groupby("hand", sort=False):
        summary.append(
            f"{hand}: lifted {int(frame['lifted'].sum())} of {len(frame)}, mean grade {frame['grade'].mean():.2f}, "
            f"{frame['wall_s'].sum():.0f} s"
        )
    columns = {
        "grade": Column("", "seed 002 Table II scale: 0 not lifted, 1-4 by the weakest slip force"),
        "weakest_slip_n": Column("N", "the smallest of the six directions' slip forces"),
        "q1": Column("", "Ferrari-Canny Q1 of the hand-object contacts after enveloping"),
        "rise_m": Column("m", "how far the object rose with the hand's 10 cm lift"),
    }
    return StageResult({"grasps": Table(grasps, columns)}, summary)


STAGE = Stage(
    name="simulate",
    code_version="1",
    section=SimulateConfig,
    reads=reads,
    writes=Outputs(tables=("grasps",)),
    run=run,
    figures=FIGURES,
    help=(
        "Grasp trials in MuJoCo (seed 002 Table I): each hand approaches each object from the side, preshapes by "
        "the iCub policy of map's robot_policies (k primitives) or not at all, closes by kinematic enveloping "
        "(Algorithm 1), lifts 10 cm and resists pulls in six directions; graded by the weakest slip force "
        "(Table II). Reads map robot_policies and the hands' models; writes <run_dir>/simulate/grasps and figures."
    ),
)
app = single_stage_app(STAGE)


def main() -> None:
    app()
