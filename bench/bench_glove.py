"""The lab's data glove end to end (``configs/lab_glove.yaml``): reading raw counts through the calibration,
the calibrated angles against the truth, and the taxonomy on the glove's 18 joints."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd

from bench.harness import Figure, benchmark, best_of, figure
from graspflow.io.artifacts import read_table
from graspflow.lab.glove import GLOVE_JOINTS, NOMINAL_GAIN_DEG_PER_COUNT, NOMINAL_OFFSET_COUNTS, SENSOR_NAMES


def _glove_config():
    from stages.registry import PIPELINE, load

    repo = Path(__file__).resolve().parents[1]
    path = repo / "configs" / "lab_glove.yaml"
    own = {"run_dir": repo / "bench-results" / "run_glove"}
    config = load(path).model_copy(update=own)
    PIPELINE.run(config, ["lab"])
    return config


def _rms_against_truth(angles: pd.DataFrame, truth: pd.DataFrame) -> float:
    both = angles.merge(truth, on=["subject", "time_s"], suffixes=("", "_true"))
    error = np.stack([both[j] - both[f"{j}_true"] for j in GLOVE_JOINTS], axis=1)
    return float(np.rad2deg(np.sqrt(np.nanmean(error**2))))


@benchmark
def glove_lab() -> list[Figure]:
    from graspflow.ingest.build import ingest
    from graspflow.taxonomy.references import load_references
    from graspflow.taxonomy.run import build_taxonomy

    config = _glove_config()
    lab = config.lab.out_dir / "glove"
    truth = read_table(lab / "truth_angles.parquet")
    sources = config.ingest.sources
    start = time.perf_counter()
    result = ingest(config.ingest)
    seconds = time.perf_counter() - start
    frames = len(result.tables["joint_angles"].frame)
    bare = best_of(lambda: [pd.read_csv(s.path, sep=r"\s+", header=None) for s in sources], repeats=1)
    angles = result.tables["joint_angles"].frame
    calibrated = _rms_against_truth(angles, truth)

    # Baseline: every sensor read with the glove's nominal gain and offset (no per-subject calibration).
    nominal = []
    for source in sources:
        log = pd.read_csv(source.path, sep=r"\s+", header=None)  # tick, time, 18 counts
        degrees = (log.iloc[:, 2:].to_numpy() - NOMINAL_OFFSET_COUNTS) * NOMINAL_GAIN_DEG_PER_COUNT
        frame = pd.DataFrame(np.deg2rad(degrees), columns=list(GLOVE_JOINTS))
        frame["subject"] = source.subject
        frame["time_s"] = log.iloc[:, 1].to_numpy()
        nominal.append(frame)
    nominal_rms = _rms_against_truth(pd.concat(nominal, ignore_index=True), truth)

    families = read_table(lab / "grasp_types.parquet")
    dimensions = dict(zip(families["grasp_type"], families["dimension"].astype(int), strict=True))
    taxonomy = build_taxonomy(
        angles,
        result.tables["trials"].frame,
        config.taxonomy,
        load_references(config.taxonomy.references),
        seed=config.seed,
        family_dimensions=dimensions,
    )
    scores = taxonomy.tables["scores"].frame.groupby("method").mean(numeric_only=True)
    n_sensors = len(SENSOR_NAMES)
    return [
        figure(
            "glove_ingest_frames_per_s",
            frames / seconds,
            "frames/s",
            higher_is_better=True,
            baseline="pandas read_csv of the same glove logs (whitespace, no header), nothing else",
            baseline_value=frames / bare,
            notes=f"{frames} frames x {n_sensors} raw sensors of {len(sources)} subjects, calibrated to "
            "18 joints, gaps counted and interpolated or split, trials segmented",
        ),
        figure(
            "glove_calibrated_rmse_deg",
            calibrated,
            "deg",
            higher_is_better=False,
            baseline="the glove's nominal gain and offset for every sensor and subject",
            baseline_value=nominal_rms,
            notes="calibrated angles against the 18 angles a perfect glove would report, all frames kept",
            bar=1.5,
        ),
        *[
            figure(
                f"glove_taxonomy_{name}",
                float(scores.loc["multiple_eigenspaces", name]),
                "",
                higher_is_better=True,
                baseline="k-means with as many clusters on the same postures",
                baseline_value=float(scores.loc["kmeans", name]),
                notes="mean over the lab glove's 3 subjects, 20 postures per grasp movement, 18 joints; "
                f"GMM: {scores.loc['gmm', name]:.3f}",
            )
            for name in ("homogeneity", "completeness", "purity", "nmi", "adjusted_rand")
        ],
        figure(
            "glove_taxonomy_kept_fraction",
            float(scores.loc["multiple_eigenspaces", "kept_fraction"]),
            "",
            higher_is_better=True,
            baseline="all postures (what k-means and GMM assign)",
            baseline_value=1.0,
            notes="share of postures in eigenspaces of order >= 1; share in eigenspaces less than half pure: "
            f"{scores.loc['multiple_eigenspaces', 'impure_share']:.3f}",
        ),
    ]
