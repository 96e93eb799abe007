"""grasp-simulate: robot hands grasp, lift and hold objects in MuJoCo; each grasp graded (the kinaesthetic paper's
Table I)."""

from __future__ import annotations

from graspflow.io.artifacts import Column, Table
from graspflow.pipeline.contract import FileInput, Input, Outputs, Stage, StageContext, StageResult, TableInput
from graspflow.robot.hand import load_hand
from graspflow.robot.registry import hand_spec, locate_model
from graspflow.sim.config import SimulateConfig
from graspflow.sim.figures import FIGURES
from graspflow.sim.run import HandSource, failure_snapshots, grasp_grid
from graspflow.sim.snapshots import failure_sheet, snapshot_sheet
from graspflow.sim.sweeps import sweep_table

SNAPSHOTS = "renders/snapshots.png"
SYNERGY_SNAPSHOTS = "renders/synergy_grasps.png"
FAILURES = "renders/failures.png"
SHEETS = {  # mode -> its snapshot sheet and title
    "enveloping": (SNAPSHOTS, "after the lift and hold (enveloping only, nominal approach)"),
    "synergy": (SYNERGY_SNAPSHOTS, "Fig. 7 grasp (mean + PC1 + PC2), after lift and hold"),
}


def _menagerie_root(config):
    cfg = config.simulate
    return cfg.menagerie_root or (config.map.menagerie_root if config.map is not None else None)


def reads(config) -> list[Input]:
    cfg = config.simulate
    items: list[Input] = []
    # the synergy grasps' table is checked by the stage, which names what makes it
    items += [TableInput("map", table, required=table != "robot_synergy_grasps") for table in cfg.map_tables]
    root = _menagerie_root(config)
    files = [locate_model(hand_spec(h), path=cfg.models.get(h), menagerie_root=root) for h in cfg.hands]
    return items + [FileInput(f) for f in files if f is not None]


def _snapshot_sheets(ctx: StageContext, snapshots: dict) -> list[str]:
    """Draw each mode's snapshots into its sheet (``SHEETS``); the summary's lines on them."""
    lines = []
    for mode, (path, title) in SHEETS.items():
        drawn = {(hand, obj): value for (hand, obj, m), value in snapshots.items() if m == mode}
        images = {key: image for key, (image, _) in drawn.items() if not isinstance(image, str)}
        if not images:
            reasons = {image for image, _ in drawn.values() if isinstance(image, str)}
            if reasons or mode == "enveloping":
                lines.append(f"{mode} snapshots skipped: {'; '.join(sorted(reasons)) or f'no {mode} trial'}")
            continue
        snapshot_sheet(ctx.output_path(path), images, {key: lifted for key, (_, lifted) in drawn.items()}, title)
        lines.append(f"drew {len(images)} snapshots (MuJoCo, headless OpenGL) to {path}")
    return lines


def run(ctx: StageContext) -> StageResult:
    cfg: SimulateConfig = ctx.section
    cfg.object_specs()  # bad objects fail before any hand is loaded
    root = _menagerie_root(ctx.config)
    sources = {name: HandSource(name, cfg.models.get(name), root) for name in cfg.hands}
    hands = {name: load_hand(name, path=cfg.models.get(name), menagerie_root=root) for name in cfg.hands}
    tables = {table: ctx.read("map", table) for table in cfg.map_tables if ctx.has("map", table)}
    snapshots: dict = {}
    grasps = grasp_grid(hands, cfg, tables, ctx.progress, seed=ctx.config.seed, sources=sources, snapshots=snapshots)
    own = "".join(f"; {hand} also {', '.join(names)}" for hand, names in cfg.hand_objects.items())
    summary = [f"{len(grasps)} trials: {', '.join(cfg.hands)} x {len(cfg.objects)} objects{own}"]
    for hand, frame in grasps[grasps["sweep"] == ""].groupby("hand", sort=False):
        in_collision = int(frame["start_in_collision"].sum())
        summary.append(
            f"{hand}: lifted {int(frame['lifted'].sum())} of {len(frame)}, mean grade {frame['grade'].mean():.2f}, "
            f"{frame['wall_s'].sum():.0f} s"
            + (f"; {in_collision} started in collision (start_in_collision)" if in_collision else "")
        )
    columns = {
        "grade": Column("", "the kinaesthetic paper's Table II scale: 0 not lifted, 1-4 by the weakest slip force"),
        "weakest_slip_n": Column("N", "the smallest of the six directions' slip forces"),
        "q1": Column("", "Ferrari-Canny Q1 of the hand-object contacts after enveloping"),
        "rise_m": Column("m", "how far the object rose with the hand's 10 cm lift"),
        "success": Column("", "DexGraspBench's test: lifted, and the grip holds 10 m N in all six directions"),
        "sweep": Column("", "'' for the Table I grid, else the variable the trial sweeps (friction, mass_kg)"),
        "grasp_type": Column("", "the object's grasp type that preshaped the trial (modes grasp_type, posture)"),
        "jitter": Column("", "the approach's jitter sample (seeded)"),
        "steps": Column("", "mj_step calls of the trial (up to the lifted state, then every pull's)"),
        "approach_turn_deg": Column("deg", "the approach's turn about its axis (0: thumb up)"),
        "start_raised_m": Column("m", "how far the open hand was raised at the start to clear the table"),
        "start_backoff_m": Column("m", "how far it was backed off along the palm normal to clear the object"),
        "start_overlap_m": Column("m", "the deepest hand overlap with the object or the table left at the start"),
        "start_in_collision": Column("", "that overlap is beyond the trial's tolerance (1 mm)"),
    }
    if cfg.render:
        summary += _snapshot_sheets(ctx, snapshots)
        failed = failure_snapshots(hands, cfg, tables, grasps, seed=ctx.config.seed, sources=sources)
        drawn = {
            reason: (label, image)
            for reason, (label, image) in failed.items()
            if image is not None and not isinstance(image, str)
        }
        if drawn:
            failure_sheet(ctx.output_path(FAILURES), drawn)
            summary.append(f"drew one failed trial for each of {len(drawn)} failure reasons to {FAILURES}")
    out = {"grasps": Table(grasps, columns)}
    if cfg.sweeps is not None:
        sweeps = sweep_table(grasps)
        out["sweeps"] = Table(
            sweeps,
            {
                "success_rate": Column("", "trials whose grip held 10 m N in all six directions, over trials"),
                "wilson_low": Column("", "Wilson 95 % interval of the success rate, lower end"),
                "wilson_high": Column("", "Wilson 95 % interval of the success rate, upper end"),
                "value": Column("", "the swept variable's value (friction coefficient, or kg)"),
            },
        )
        for (hand, obj, sweep), frame in sweeps.groupby(["hand", "object", "sweep"], sort=False):
            rates = ", ".join(f"{v:g}: {r:.2f}" for v, r in zip(frame["value"], frame["success_rate"], strict=True))
            summary.append(f"{hand} {obj} {sweep} sweep, success rate by value: {rates}")
    return StageResult(out, summary)


STAGE = Stage(
    name="simulate",
    code_version="13",
    section=SimulateConfig,
    reads=reads,
    writes=Outputs(tables=("grasps", "sweeps"), files=(SNAPSHOTS, SYNERGY_SNAPSHOTS, FAILURES)),
    run=run,
    figures=FIGURES,
    help=(
        "Grasp trials in MuJoCo (the kinaesthetic paper's Table I): each hand approaches each object (from the side, "
        "or as "
        "simulate.approach says), preshapes by the iCub policy of map's robot_policies (k primitives), by the "
        "object's grasp type (robot_grasp_types, robot_postures) or not at all, or closes along the contactpose "
        "paper's Fig. 7 synergy (robot_synergy_grasps); closes by kinematic enveloping "
        "(Algorithm 1), lifts 10 cm and resists pulls in six directions; graded by the weakest slip force "
        "(Table II); optional friction and mass sweeps with success rates. Reads the map tables its modes "
        "need and the hands' models; writes <run_dir>/simulate/grasps, sweeps and figures."
    ),
)
