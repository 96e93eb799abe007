"""Shared fixtures: where the real recordings are, small synthetic recordings, a CLI runner."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

REPO = Path(__file__).resolve().parents[1]
# A stage that reads another stage's output without declaring it fails the run (graspflow.pipeline.reads).
os.environ["GRASPFLOW_CHECK_READS"] = "1"


def _shared_root() -> Path:
    return Path(os.environ.get("GRASPFLOW_SHARED", REPO.parent / "shared"))


def _shared_folder(folder: Path, what: str) -> Path:
    """``folder`` of the shared data; skip without it, fail when GRASPFLOW_REQUIRE_SHARED=1 (CI)."""
    if not folder.is_dir():
        reason = f"{what} not found at {folder} (set GRASPFLOW_SHARED to the shared folder)"
        if os.environ.get("GRASPFLOW_REQUIRE_SHARED") == "1":
            pytest.fail(reason + " and GRASPFLOW_REQUIRE_SHARED=1")
        pytest.skip(reason)
    return folder


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data`` (or ``$GRASPFLOW_SHARED/data``)."""
    return _shared_folder(_shared_root() / "data", "real recordings")


@pytest.fixture(scope="session")
def menagerie_root() -> Path:
    """The MuJoCo Menagerie hand folders of ``../shared/models`` (no network here)."""
    return _shared_folder(_shared_root() / "models" / "menagerie", "robot hand models")


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


def hand_markers(n_frames: int = 200, rate_hz: float = 100.0, seed: int = 0) -> tuple[list[str], np.ndarray]:
    """Five markers about a hand's size apart, moving smoothly, in millimetres."""
    rng = np.random.default_rng(seed)
    base = np.array([[0, 0, 0], [80, 0, 0], [80, 60, 0], [150, 30, 10], [120, -40, 20]], dtype=float)
    t = np.arange(n_frames) / rate_hz
    drift = np.stack([100 * np.sin(t), 50 * np.cos(t), 20 * t], axis=1)
    xyz = base[None] + drift[:, None] + rng.normal(0, 0.3, (n_frames, len(base), 3))
    return ["hand_top", "hand_left", "hand_right", "index_tip", "thumb_tip"], xyz


def write_qualisys_tsv(
    path: Path,
    labels,
    xyz_mm: np.ndarray,
    rate_hz: float = 100.0,
    *,
    time=None,
    frame_time_columns: bool = True,
) -> Path:
    """A Qualisys TSV export in the layout of QTM (header block, Frame/Time columns, mm)."""
    n = xyz_mm.shape[0]
    time = np.arange(n) / rate_hz if time is None else np.asarray(time)
    lines = [
        f"NO_OF_FRAMES\t{n}",
        "NO_OF_CAMERAS\t7",
        f"NO_OF_MARKERS\t{len(labels)}",
        f"FREQUENCY\t{rate_hz:g}",
        "NO_OF_ANALOG\t0",
        "ANALOG_FREQUENCY\t0",
        "DESCRIPTION\t--",
        "TIME_STAMP\t2021-08-26, 15:19:24.317",
        "DATA_INCLUDED\t3D",
        "MARKER_NAMES\t" + "\t".join(labels),
        "TRAJECTORY_TYPES\t" + "\t".join("Measured" for _ in labels),
    ]
    if frame_time_columns:
        lines.append("Frame\tTime\t" + "\t".join(f"{m} {a}" for m in labels for a in "XYZ"))
    for i in range(n):
        values = "\t".join("nan" if np.isnan(v) else f"{v:.3f}" for v in xyz_mm[i].ravel())
        lead = f"{i + 1}\t{time[i]:.5f}\t" if frame_time_columns else ""
        lines.append(lead + values)
    path.write_text("\n".join(lines) + "\n")
    return path


def make_lab(cfg, seed: int) -> dict:
    """Run the lab stage for a ``LabConfig`` and return its commit record (outputs with their sha256)."""
    from graspflow.io.commit import read_commit
    from stages.registry import PIPELINE, Config

    PIPELINE.run(Config(run_dir=cfg.out_dir.parent / "runs", seed=seed, lab=cfg), ["lab"])
    return read_commit(cfg.out_dir)


def write_yaml(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def lab_mocap_fit_config(root: Path, *, run_dir: Path, objects: int, seed: int, fit: str) -> str:
    """A config that generates one lab mocap session, ingests it and fits it with the ``fit`` section (YAML)."""
    return f"""
run_dir: {run_dir}
seed: {seed}
lab:
  out_dir: {root}/data
  mocap: {{subjects: 1, sessions: 1, objects: {objects}}}
  contactpose: null
  icub: null
  cups: null
ingest:
  sources:
    - {{kind: c3d, path: {root}/data/mocap/S1_session1.c3d, subject: S1,
       segmentation: {{kind: table, path: {root}/data/mocap/S1_session1_trials.csv}}}}
fit: {fit}
"""


@pytest.fixture(scope="session")
def small_map_run(tmp_path_factory):
    """A small lab (one subject, two grasps, four iCub demonstrations) through fit, decompose and map onto
    the two hands graspflow builds."""
    from stages.main import app

    root = tmp_path_factory.mktemp("map")
    text = lab_mocap_fit_config(root, run_dir=root / "run", objects=2, seed=2, fit="{calibration: {frames: 30}}")
    text = text.replace("  icub: null\n", "  icub: {demonstrations: 4}\n")
    text = text.replace(
        "fit:", f"    - {{kind: icub_grasp, path: {root}/data/icub, subject: icub, rate_hz: 10}}\nfit:", 1
    )
    text += """decompose:
  methods: []
  temporal: {subject: icub, primitives: 3, clusters: 5}
map:
  hands: [icub, rbo3]
  sequences: {trials: 1}
"""
    config = root / "map.yaml"
    config.write_text(text)
    result = CliRunner().invoke(app, ["run", str(config)])
    assert result.exit_code == 0, result.output
    return root, config, result.output
