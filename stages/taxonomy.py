"""grasp-taxonomy: joint angles of grasp movements -> Multiple Eigenspaces per subject, named after Cutkosky's types."""

from __future__ import annotations

from graspflow.errors import ArtifactError
from graspflow.io.artifacts import artifact_path, read_table
from graspflow.taxonomy.figures import delta_histograms, eigenspace_extremes, eigenspace_sizes
from graspflow.taxonomy.references import load_references
from graspflow.taxonomy.run import build_taxonomy
from stages.common import StageContext, StageOutput, StageSpec, joint_angles_input, single_stage_app


def _inputs(config) -> list:
    return [joint_angles_input(config, config.taxonomy.source), artifact_path(config.stage_dir("ingest"), "trials")]


def _family_dimensions(truth: str) -> dict[str, int] | None:
    if truth != "lab":
        return None
    from graspflow.lab.grasp_types import grasp_types

    return {t.name: t.dimension for t in grasp_types()}


def run(ctx: StageContext) -> StageOutput:
    cfg = ctx.config.taxonomy
    angles_path, trials_path = _inputs(ctx.config)
    for path, stage in ((angles_path, angles_path.parent.name), (trials_path, "ingest")):
        if not path.is_file():
            raise ArtifactError(f"{path}: not found", hint=f"run the {stage} stage first")
    base_dir = ctx.config.source_file.parent if ctx.config.source_file else None
    references = load_references(cfg.references, base_dir)
    result = build_taxonomy(
        read_table(angles_path),
        read_table(trials_path),
        cfg,
        references,
        seed=ctx.config.seed,
        family_dimensions=_family_dimensions(cfg.truth),
        progress=ctx.progress("taxonomy subjects"),
    )
    tables = {name: table for name, table in result.tables.items() if len(table.frame)}
    figures = {
        "delta_histograms": delta_histograms(result.subjects, cfg.pca_components),
        "eigenspace_extremes": eigenspace_extremes(result.subjects),
        "eigenspace_sizes": eigenspace_sizes(result.subjects),
    }
    return StageOutput(tables, result.summary, figures)


STAGE = StageSpec(name="taxonomy", code_version="7", input_files=_inputs, run=run)

HELP = (
    "Build a data-driven grasp taxonomy with Multiple Eigenspaces (seed 000, section 3): 20 postures per grasp "
    "movement from <run_dir>/fit/joint_angles (or ingest's), eigenspaces per subject, each named after the nearest "
    "Cutkosky (1989) reference posture; writes <run_dir>/taxonomy/eigenspaces, eigenspace_basis, assignments, "
    "scores (k-means, GMM and PCA baselines) and figures."
)
app = single_stage_app(STAGE, HELP)


def main() -> None:
    app()
