"""The virtual lab: its files read back through the real readers, and they are physically plausible."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from graspflow.hand.joint_sets import human_limits
from graspflow.hand.joints import CONTACTPOSE23, GABICCINI26, ICUB9
from graspflow.io.artifacts import read_provenance, read_table
from graspflow.io.c3d import read_c3d
from graspflow.io.contactpose import find_annotation_files, read_contactpose_annotation, read_contactpose_index
from graspflow.io.icub import find_icub_files, read_icub_grasp
from graspflow.lab.anatomy import forward_kinematics, sample_hand
from graspflow.lab.config import ContactPoseLab, CupsLab, ICubLab, LabConfig, MocapLab
from graspflow.lab.contactpose import simulate_contactpose
from graspflow.lab.skin import lab_marker_layout, marker_positions, sample_skin
from stages.main import app
from stages.registry import PIPELINE, Config
from tests.conftest import make_lab

N_OBJECTS = 10
SMALL = dict(
    mocap=MocapLab(subjects=1, sessions=1, objects=N_OBJECTS),
    contactpose=ContactPoseLab(participants=3, objects=6),
    icub=ICubLab(),
    cups=CupsLab(objects=4, samples=40, test_objects=1),
)


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    out = tmp_path_factory.mktemp("lab") / "data"
    cfg = LabConfig(out_dir=out, **SMALL)
    manifest = make_lab(cfg, seed=7)
    return cfg, manifest


def test_mocap_reads_back_through_ezc3d(lab):
    cfg, _ = lab
    rec = read_c3d(cfg.out_dir / "mocap" / "S1_session1.c3d")
    assert rec.positions_m.shape == ((N_OBJECTS * 12 + 2) * 480, 27, 3)  # + the 2 s flat-hand reference
    assert rec.rate_hz == 480.0
    trials = pd.read_csv(cfg.out_dir / "mocap" / "S1_session1_trials.csv")
    assert len(trials) == N_OBJECTS + 1 and trials["end_s"].iloc[-1] == N_OBJECTS * 12.0 + 2.0
    assert trials["label"].iloc[0] == "reference_flat"
    truth = read_table(cfg.out_dir / "mocap" / "truth_angles.parquet")
    assert len(truth) == rec.n_frames and set(GABICCINI26) <= set(truth.columns)
    assert truth["grasp_type"].nunique() == N_OBJECTS + 1  # 10 grasp types and the reference
    # The truth's trial numbers are the ones ingest gives the rows of the trials table.
    assert truth.groupby("trial")["time_s"].min().round(6).tolist() == trials["start_s"].round(6).tolist()


def test_markers_on_one_rigid_segment_keep_their_distance(lab):
    cfg, _ = lab
    rec = read_c3d(cfg.out_dir / "mocap" / "S1_session1.c3d")
    a, b = rec.labels.index("palm_index_base"), rec.labels.index("palm_middle_shaft")
    distance = np.linalg.norm(rec.positions_m[:, a] - rec.positions_m[:, b], axis=1) * 1000
    distance = distance[np.isfinite(distance)]
    # Two markers with 0.5 mm noise per coordinate: sd of their distance about 0.7 mm.
    assert 0.4 < distance.std() < 1.0
    # Across a joint the distance changes by centimetres.
    c = rec.labels.index("index_nail")
    across = np.linalg.norm(rec.positions_m[:, a] - rec.positions_m[:, c], axis=1) * 1000
    assert np.nanstd(across) > 5.0


def test_true_angles_stay_inside_the_joint_limits(lab):
    cfg, _ = lab
    lower, upper = human_limits(GABICCINI26)
    truth = read_table(cfg.out_dir / "mocap" / "truth_angles.parquet")[list(GABICCINI26)].to_numpy()
    assert np.all(truth >= lower - 1e-12) and np.all(truth <= upper + 1e-12)
    cp = read_table(cfg.out_dir / "contactpose" / "truth_angles.parquet")
    lower23, upper23 = human_limits(CONTACTPOSE23)
    values = cp[list(CONTACTPOSE23)].to_numpy()
    assert np.all(values >= lower23 - 1e-12) and np.all(values <= upper23 + 1e-12)
    # ...and they move: the grasps span tens of degrees, not a fixed posture.
    assert np.ptp(np.rad2deg(truth[:, GABICCINI26.index("index_pip_flex")])) > 40


def test_soft_tissue_displacement_grows_with_flexion():
    rng = np.random.default_rng(3)
    hand = sample_hand("S", rng)
    markers = lab_marker_layout(hand)
    skin = sample_skin(markers, rng, sta_mm=4.0)
    angles = np.zeros((10, 26))
    flexion = np.deg2rad(np.linspace(0, 90, 10))
    angles[:, GABICCINI26.index("index_mcp_flex")] = flexion
    world = forward_kinematics(hand, angles, np.broadcast_to(np.eye(4), (10, 4, 4)))
    with_sta = marker_positions(hand, markers, skin, world, angles)
    without = marker_positions(hand, markers, skin, world, angles, with_sta=False)
    k = [m.name for m in markers].index("index_knuckle")
    shift_mm = np.linalg.norm(with_sta[:, k] - without[:, k], axis=1) * 1000
    assert shift_mm[0] == pytest.approx(0.0, abs=1e-9)
    assert np.all(np.diff(shift_mm) > 0)  # strictly growing with flexion
    assert 2.0 < shift_mm[-1] < 6.5  # a few millimetres at full flexion
    far = [m.name for m in markers].index("palm_middle_shaft")
    assert np.allclose(with_sta[:, far], without[:, far])  # markers away from joints do not slide


def test_occlusions_match_the_configured_fraction_and_hit_the_thumb_most(lab):
    cfg, _ = lab
    rec = read_c3d(cfg.out_dir / "mocap" / "S1_session1.c3d")
    hidden = np.isnan(rec.positions_m).any(axis=2)
    assert hidden.mean() == pytest.approx(cfg.mocap.occlusion_fraction, abs=0.006)
    per_marker = dict(zip(rec.labels, hidden.mean(axis=0), strict=True))
    assert per_marker["thumb_nail"] > 2 * per_marker["palm_middle_shaft"]
    truth = read_table(cfg.out_dir / "mocap" / "truth_angles.parquet", columns=["phase"])
    closed = truth["phase"].isin(["closure", "hold"]).to_numpy()
    assert hidden[closed].mean() > 1.5 * hidden[~closed].mean()  # more gaps while the hand closes


def test_contactpose_files_read_back_in_both_schemas(lab):
    cfg, _ = lab
    folder = cfg.out_dir / "contactpose"
    files = find_annotation_files(folder)
    index = read_contactpose_index(folder / "datapoints.json")
    assert len(files) == len(index) > 0
    grasps = [read_contactpose_annotation(p) for p in files]
    assert {(g.participant, g.object, g.intent) for g in grasps} == set(index.itertuples(index=False, name=None))
    truth = read_table(folder / "truth_angles.parquet")
    assert sum(len(g.hands) for g in grasps) == len(truth)
    old = [g for g in grasps if not g.has_moving_flags]
    assert 0 < len(old) < len(grasps) and all(h.moving is None for g in old for h in g.hands)
    bimanual = [g for g in grasps if len(g.hands) == 2]
    assert all(g.intent == "use" for g in bimanual)


def test_contactpose_leaves_out_about_a_fifth_of_the_combinations():
    grasps, _ = simulate_contactpose(ContactPoseLab(participants=20, objects=25), np.random.default_rng(1))
    present = len(grasps) / (20 * 25 * 2)
    assert 0.75 < present < 0.85


def test_icub_demonstrations_read_back_with_stationary_ends_and_contact(lab):
    cfg, _ = lab
    files = find_icub_files(cfg.out_dir / "icub")
    assert len(files) == 8
    truth = read_table(cfg.out_dir / "icub" / "truth.parquet")
    for path in files:
        demo = read_icub_grasp(path)
        n = demo.encoders_deg.shape[0]
        assert 96 <= n <= 156 and demo.encoders_deg.shape[1] == len(ICUB9)
        rows = truth[truth["demonstration"] == demo.repetition]
        reach = rows["phase"].to_numpy() == "reach"
        # Stationary while reaching: encoder noise only (0.3 deg).
        assert demo.encoders_deg[reach].std(axis=0).max() < 0.6
        assert np.ptp(demo.encoders_deg, axis=0).max() > 60
        # The tactile line is max(255 - taxel) and rises while in contact.
        np.testing.assert_allclose(demo.fingertip_contact, (255 - demo.taxels).max(axis=2))
        contact = rows["contact"].to_numpy()
        assert contact.any() and not contact[reach].any()
        assert demo.fingertip_contact[contact, 1].mean() > demo.fingertip_contact[~contact, 1].mean() + 10


def test_cups_modalities_and_split(lab):
    cfg, _ = lab
    path = cfg.out_dir / "cups" / "multimodal.parquet"
    cups = read_table(path)
    shapes = read_provenance(path)["extra"]["shapes"]
    assert len(cups) == 40 and cups["object"].nunique() == 4
    assert (cups.groupby("object")["split"].nunique() == 1).all()
    assert cups.loc[cups["split"] == "test", "object"].nunique() == 1
    row = cups.iloc[0]
    sizes = {m: len(row[m]) for m in ("depth", "silhouette", "contact", "markers", "grasp_onehot")}
    assert sizes == {"depth": 61 * 46, "silhouette": 144 * 100, "contact": 144 * 100, "markers": 81, "grasp_onehot": 3}
    assert sum(sizes.values()) == 31690 and shapes["depth"] == [61, 46]
    for _, r in cups.iterrows():
        assert set(np.unique(r["silhouette"])) <= {0.0, 1.0}
        assert np.all(r["contact"] <= r["silhouette"])  # contacts lie on the object
        assert r["grasp_onehot"].sum() == 1 and r["grasp_onehot"].argmax() == ("handle", "above", "side").index(
            r["grasp_type"]
        )
        depth = r["depth"][r["depth"] > 0]
        assert 0.4 < depth.min() and depth.max() < 0.7  # the cup seen from about 55 cm
    assert cups["contact"].apply(np.sum).gt(0).mean() > 0.9


def test_same_seed_same_files_other_seed_other_files(lab, tmp_path):
    cfg, manifest = lab
    again = make_lab(cfg.model_copy(update={"out_dir": tmp_path / "again"}), seed=7)
    recordings = lambda record: {k: v for k, v in record["outputs"].items() if not k.endswith(".parquet")}  # noqa: E731
    assert recordings(again) == recordings(manifest)  # tables record their folder in the config hash
    for table in ("mocap/truth_angles", "icub/truth", "cups/multimodal"):
        pd.testing.assert_frame_equal(
            read_table(tmp_path / "again" / f"{table}.parquet"), read_table(cfg.out_dir / f"{table}.parquet")
        )
    other = make_lab(
        LabConfig(out_dir=tmp_path / "other", mocap=None, contactpose=None, icub=SMALL["icub"], cups=None), seed=8
    )
    assert other["outputs"]["icub/cuboid_1.txt"] != manifest["outputs"]["icub/cuboid_1.txt"]


def test_lab_staleness_and_cli(lab, tmp_path, runner):
    cfg, _ = lab
    assert PIPELINE.status("lab", Config(run_dir=tmp_path, seed=7, lab=cfg)) is None
    assert PIPELINE.status("lab", Config(run_dir=tmp_path, seed=8, lab=cfg)) == "its config section changed"
    config = tmp_path / "lab.yaml"
    config.write_text(
        f"seed: 7\nlab:\n  out_dir: {cfg.out_dir}\n  mocap: {json.dumps(SMALL['mocap'].model_dump())}\n"
        f"  contactpose: {json.dumps(SMALL['contactpose'].model_dump())}\n"
        f"  icub: {json.dumps(SMALL['icub'].model_dump())}\n"
        f"  cups: {json.dumps(SMALL['cups'].model_dump())}\n"
    )
    result = runner.invoke(app, ["lab", str(config)])
    assert result.exit_code == 0 and "lab: up to date" in result.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"lab:\n  out_dir: {tmp_path}/x\n  icub: {{min_samples: 150, max_samples: 100}}\n")
    result = runner.invoke(app, ["lab", str(bad)])
    assert result.exit_code == 2
    assert "lab.icub: max_samples 100 is below min_samples 150" in result.stderr
    assert not (tmp_path / "x").exists()


def test_run_generates_missing_lab_data_then_ingests_it(tmp_path, runner):
    config = tmp_path / "configs" / "small.yaml"
    config.parent.mkdir()
    config.write_text(f"""
run_dir: {tmp_path / "run"}
seed: 3
lab:
  out_dir: ../data/lab
  mocap: {{subjects: 1, sessions: 1, objects: 3}}
  contactpose: {{participants: 2, objects: 3}}
  icub: {{demonstrations: 2}}
  cups: null
ingest:
  sources:
    - {{kind: c3d, path: ../data/lab/mocap/S1_session1.c3d, subject: S1,
       segmentation: {{kind: table, path: ../data/lab/mocap/S1_session1_trials.csv}}}}
    - {{kind: contactpose, path: ../data/lab/contactpose, index: ../data/lab/contactpose/datapoints.json}}
    - {{kind: icub_grasp, path: ../data/lab/icub, rate_hz: 10}}
""")
    result = runner.invoke(app, ["run", str(config), "-q"])
    assert result.exit_code == 0, result.output
    assert "lab: ran (no artifacts yet)" in result.stderr and "ingest: ran" in result.stderr
    trials = read_table(tmp_path / "run" / "ingest" / "trials.parquet")
    c3d = trials[trials["kind"] == "c3d"]
    assert len(c3d) == 4 and (c3d["n_frames"].iloc[1:] == 5760).all() and c3d["label"].notna().all()
    assert (trials["kind"] == "icub_grasp").sum() == 2
    again = runner.invoke(app, ["run", str(config), "-q"])
    assert "lab: up to date" in again.stderr and "ingest: up to date" in again.stderr


def _stored_opposition_thumbs() -> dict:
    import yaml

    from graspflow.lab.grasp_types import OPPOSITION_FILE

    return yaml.safe_load(OPPOSITION_FILE.read_text())


def test_the_stored_opposition_thumbs_are_the_solved_ones():
    """The thumb postures the lab's families are built from are what the solver gives today (to 1e-6 rad,
    where BLAS kernels differ by 1e-7): the stored file is not stale. One family here; all in the slow tests."""
    from graspflow.lab.grasp_types import solve_opposition_thumbs

    solved = solve_opposition_thumbs(("thumb_index",))
    np.testing.assert_allclose(_stored_opposition_thumbs()["thumb_index"], solved["thumb_index"], atol=1e-6, rtol=0)


@pytest.mark.slow
def test_every_stored_opposition_thumb_is_the_solved_one():
    from graspflow.lab.grasp_types import solve_opposition_thumbs

    stored, solved = _stored_opposition_thumbs(), solve_opposition_thumbs()
    assert sorted(stored) == sorted(solved)
    for name, rows in solved.items():
        np.testing.assert_allclose(stored[name], rows, atol=1e-6, rtol=0, err_msg=name)
