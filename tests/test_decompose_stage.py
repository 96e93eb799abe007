"""The decompose stage end to end: lab glove-like angles, lab iCub demonstrations, small lab cups."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from graspflow.hand.joints import INNER_HAND_JOINTS
from graspflow.io.artifacts import read_provenance, read_table
from graspflow.lab.postures import closing_postures
from stages.main import app
from tests.conftest import write_yaml


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    root = tmp_path_factory.mktemp("decompose")
    postures = closing_postures(120, np.random.default_rng(0))
    glove = postures.rename(columns={"movement": "trial", "label": "grasp"})
    glove["subject"] = "S1"
    glove["time_s"] = glove["trial"] * 10.0 + glove["step"] * 0.05
    glove.to_csv(root / "glove.csv", index=False)
    mapping = ", ".join(f"{j}: {j}" for j in INNER_HAND_JOINTS)
    config = f"""
run_dir: {root}/run
seed: 0
lab:
  out_dir: {root}/lab
  mocap: null
  contactpose: null
  icub: {{demonstrations: 8}}
  cups: {{objects: 6, samples: 48, test_objects: 2, depth_shape: [12, 10], silhouette_shape: [20, 16]}}
ingest:
  sources:
    - {{kind: joint_angles, name: glove, path: {root}/glove.csv, units: rad, columns: {{{mapping}}},
       time_column: time_s, subject_column: subject, trial_column: trial, label_column: grasp}}
    - {{kind: icub_grasp, name: icub, path: {root}/lab/icub, subject: icub, rate_hz: 10}}
decompose:
  methods: [pca, ica, nmf, nmfsc, kmeans]
  components: 4
  postures: {{selection: movement, frames_per_movement: 20, sources: [glove]}}
  temporal: {{subject: icub, primitives: 3, clusters: 7}}
  multimodal: {{path: {root}/lab/cups/multimodal.parquet, components: [4, 8, all], predict_components: [8],
               max_iter: 60}}
"""
    return root, write_yaml(root / "c.yaml", config)


def test_decompose_stage_writes_every_method_and_both_papers_tables(project, runner):
    root, config = project
    result = runner.invoke(app, ["run", str(config), "--quiet"])
    assert result.exit_code == 0, result.stderr
    out = root / "run" / "decompose"
    synergies = read_table(out / "synergies.parquet")
    assert set(synergies.method) == {"pca", "ica", "nmf", "nmfsc", "kmeans"} and set(synergies.subject) == {"all"}
    nmfsc = synergies[(synergies.method == "nmfsc") & (synergies.component > 0)]
    assert np.allclose(nmfsc.sparseness, 0.5, atol=1e-6)  # the requested sparseness, reached
    pca = synergies[(synergies.method == "pca") & (synergies.component > 0)][list(INNER_HAND_JOINTS)].to_numpy()
    assert np.allclose(pca @ pca.T, np.eye(len(pca)), atol=1e-9)
    variance = read_table(out / "pca_variance.parquet")
    assert np.all(np.diff(variance.cumulative_variance_ratio) >= 0)
    assert variance.cumulative_variance_ratio.iloc[-1] == pytest.approx(1.0)
    rmse = read_table(out / "temporal_rmse.parquet")
    assert set(rmse.primitives) == set(range(1, 10)) and rmse.trial.nunique() == 8
    # the lab's demonstrations are built from 3 primitives: three reconstruct them to the noise
    assert rmse[rmse.primitives == 3].rmse_deg.max() < 1.0 < rmse[rmse.primitives == 1].rmse_deg.max()
    policy = read_table(out / "temporal_policy.parquet")
    assert len(policy) == 100 * policy.object.nunique() and policy.t.iloc[0] == 0.0 and policy.t.iloc[-1] == 1.0
    table1 = read_table(out / "multimodal_table1.parquet").set_index(["method", "components"])
    assert set(table1.index.get_level_values(0)) == {"kmeans", "pca", "nmf", "nmfsc"}
    assert table1.loc[("pca", "all"), "nmse_train"] < 1e-12
    assert "paper_nmse_test" in table1.columns
    table2 = read_table(out / "multimodal_table2.parquet")
    assert set(table2.components) == {"8"} and np.all(np.isfinite(table2.fingertip_error_mm_test))
    assert "paper_fingertip_error_mm_test" in table2.columns  # NaN here: the paper has 150 and 250 only
    for name in ("pca_cumulative_variance", "pca_posture_strips", "ica_posture_strips", "temporal_rmse"):
        assert (out / "figures" / f"{name}.png").stat().st_size > 5_000


def _glove_config(root, tmp_path, decompose: str):
    """Ingest the module's glove file alone into tmp_path/run, then decompose with the given section."""
    mapping = ", ".join(f"{j}: {j}" for j in INNER_HAND_JOINTS)
    return write_yaml(
        tmp_path / "c.yaml",
        f"""
run_dir: {tmp_path}/run
ingest:
  sources:
    - {{kind: joint_angles, name: glove, path: {root}/glove.csv, units: rad, columns: {{{mapping}}},
       time_column: time_s, subject_column: subject, trial_column: trial, label_column: grasp}}
decompose:
{decompose}
""",
    )


def test_per_subject_synergies(project, runner, tmp_path):
    root, _ = project
    config = _glove_config(
        root, tmp_path, "  methods: [pca, nmfsc]\n  components: 3\n  postures: {per_subject: true, selection: all}"
    )
    result = runner.invoke(app, ["run", str(config), "--quiet"])
    assert result.exit_code == 0, result.stderr
    synergies = read_table(tmp_path / "run" / "decompose" / "synergies.parquet")
    assert set(synergies.subject) == {"S1"}  # the glove file holds one subject
    assert set(synergies.method) == {"pca", "nmfsc"}


def test_decompose_without_fitted_angles_names_the_stage_to_run(tmp_path, runner):
    config = write_yaml(tmp_path / "c.yaml", f"run_dir: {tmp_path}/run\ndecompose: {{}}\n")
    result = runner.invoke(app, ["run", str(config)])
    assert result.exit_code == 2
    line = result.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ") and "joint_angles.parquet: not found" in line


def test_temporal_subject_that_does_not_exist_is_one_line(project, runner, tmp_path):
    root, config = project
    runner.invoke(app, ["run", str(config), "--quiet", "--until", "ingest"])
    text = config.read_text().replace("subject: icub, primitives", "subject: robot7, primitives")
    text = text.replace(f"run_dir: {root}/run", f"run_dir: {root}/run")
    other = write_yaml(tmp_path / "c.yaml", text)
    before = sorted(p.name for p in (root / "run" / "decompose").glob("*.parquet"))
    result = runner.invoke(app, ["run", str(other), "--only", "decompose"])
    assert result.exit_code == 2
    assert "temporal: no joint angles of subject 'robot7'" in result.stderr.strip().splitlines()[-1]
    assert sorted(p.name for p in (root / "run" / "decompose").glob("*.parquet")) == before
    assert pd.read_parquet(root / "run" / "decompose" / "synergies.parquet").shape[0] > 0


def test_temporal_synergies_of_glove_angles_without_a_tactile_table(project, runner, tmp_path):
    """The tactile table is an optional input: a glove subject has none, and its 24 joints are used."""
    root, _ = project
    config = _glove_config(root, tmp_path, "  methods: []\n  temporal: {subject: S1, primitives: 3, clusters: 5}")
    result = runner.invoke(app, ["run", str(config), "--quiet"])
    assert result.exit_code == 0, result.stderr
    assert not (tmp_path / "run" / "ingest" / "tactile.parquet").exists()
    out = tmp_path / "run" / "decompose"
    rmse = read_table(out / "temporal_rmse.parquet")
    assert list(dict.fromkeys(rmse.joint)) == list(INNER_HAND_JOINTS) and rmse.trial.nunique() == 120
    primitives = read_table(out / "temporal_primitives.parquet")
    assert len(primitives) == 3 and set(INNER_HAND_JOINTS) <= set(primitives.columns)
    assert not {"wrist_flex", "wrist_dev"} & set(primitives.columns)  # absent joints stay absent
    assert (out / "figures" / "temporal_policy_splines.png").stat().st_size > 5_000
    inputs = read_provenance(out / "temporal_rmse.parquet")["inputs"]
    assert not any(name.endswith("tactile.parquet") for name in inputs)


def test_temporal_on_too_few_joints_is_one_line(tmp_path, runner):
    frame = pd.DataFrame({"t": np.arange(40) / 10, "index_mcp_flex": np.linspace(0, 1, 40), "subj": "g"})
    frame.to_csv(tmp_path / "glove.csv", index=False)
    config = write_yaml(
        tmp_path / "c.yaml",
        f"""
run_dir: {tmp_path}/run
ingest:
  sources:
    - {{kind: joint_angles, path: {tmp_path}/glove.csv, units: rad, columns: {{index_mcp_flex: index_mcp_flex}},
       time_column: t, subject_column: subj}}
decompose:
  methods: []
  temporal: {{subject: g}}
""",
    )
    result = runner.invoke(app, ["run", str(config)])
    assert result.exit_code == 2
    line = result.stderr.strip().splitlines()[-1]
    assert line == (
        "error: decompose: temporal: 1 joint(s) recorded in every trial (index_mcp_flex); at least 2 are needed"
    )
    assert not (tmp_path / "run" / "decompose").exists() or not any((tmp_path / "run" / "decompose").glob("*.parquet"))


def test_the_seed_reaches_nmf_sc_and_the_same_seed_gives_identical_artifacts(project, runner, tmp_path):
    root, _ = project
    section = "  methods: [nmfsc]\n  components: 3\n  postures: {selection: final}"
    frames = {}
    for name, seed in (("a", 0), ("b", 0), ("c", 1)):
        folder = tmp_path / name
        folder.mkdir()
        config = _glove_config(root, folder, section)
        config.write_text(f"seed: {seed}\n" + config.read_text())
        result = runner.invoke(app, ["run", str(config), "--quiet"])
        assert result.exit_code == 0, result.stderr
        frames[name] = read_table(folder / "run" / "decompose" / "synergies.parquet")
    pd.testing.assert_frame_equal(frames["a"], frames["b"])
    joints = [j for j in INNER_HAND_JOINTS if j in frames["a"].columns]
    assert not np.allclose(frames["a"][joints].to_numpy(), frames["c"][joints].to_numpy())
