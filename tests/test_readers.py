"""Readers on synthetic files whose content is known exactly: C3D, Qualisys variants, CSV, angle tables."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import scipy.io

from graspflow.io.artifacts import read_table
from graspflow.io.c3d import read_c3d, write_c3d
from graspflow.io.qualisys import read_qualisys_tsv
from stages.main import app
from tests.conftest import hand_markers, write_qualisys_tsv


def test_c3d_roundtrip_with_gaps_and_units(tmp_path):
    labels, xyz_mm = hand_markers(300, 480.0)
    xyz_m = xyz_mm / 1000.0
    xyz_m[40:60, 4] = np.nan  # a thumb-tip gap
    write_c3d(tmp_path / "a.c3d", labels, xyz_m, 480.0)
    rec = read_c3d(tmp_path / "a.c3d")
    assert rec.labels == tuple(labels) and rec.rate_hz == 480.0
    np.testing.assert_allclose(rec.positions_m, xyz_m, atol=1e-7, equal_nan=True)  # float32 in the file
    assert np.isnan(rec.positions_m[40:60, 4]).all() and not np.isnan(rec.positions_m[60:, 4]).any()
    np.testing.assert_allclose(np.diff(rec.time_s), 1 / 480.0)


def test_c3d_in_metres_is_read_as_metres(tmp_path):
    import ezc3d

    labels, xyz_mm = hand_markers(30)
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [100.0]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = tuple(labels)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["m"]
    points = np.ones((4, len(labels), 30))
    points[:3] = np.transpose(xyz_mm / 1000.0, (2, 1, 0))
    c3d["data"]["points"] = points
    del c3d["data"]["rotations"]
    c3d.write(str(tmp_path / "m.c3d"))
    np.testing.assert_allclose(read_c3d(tmp_path / "m.c3d").positions_m, xyz_mm / 1000.0, atol=1e-6)
    np.testing.assert_allclose(read_c3d(tmp_path / "m.c3d", units="mm").positions_m, xyz_mm / 1e6, atol=1e-9)


def test_old_qualisys_export_without_frame_time_and_zero_gaps(tmp_path):
    labels, xyz = hand_markers(100)
    xyz[10:15, 1] = 0.0  # older QTM versions write a gap as 0 0 0
    write_qualisys_tsv(tmp_path / "old.tsv", labels, xyz, 200.0, frame_time_columns=False)
    rec = read_qualisys_tsv(tmp_path / "old.tsv")
    assert rec.rate_hz == 200.0
    np.testing.assert_allclose(rec.time_s, np.arange(100) / 200.0)
    assert np.isnan(rec.positions_m[10:15, 1]).all() and np.isfinite(rec.positions_m[15:, 1]).all()
    np.testing.assert_allclose(rec.positions_m[20], xyz[20] / 1000.0, atol=1e-6)


def _run(runner, tmp_path, sources: str):
    config = tmp_path / "c.yaml"
    config.write_text(f"run_dir: {tmp_path / 'run'}\ningest:\n  sources:\n{sources}")
    result = runner.invoke(app, ["run", str(config), "-q"])
    assert result.exit_code == 0, result.output
    return {p.stem: read_table(p) for p in (tmp_path / "run" / "ingest").glob("*.parquet")}


def test_csv_markers_with_pattern_and_with_column_map(tmp_path, runner):
    labels, xyz = hand_markers(50)
    table = {"time": np.arange(50) / 50.0}
    for m, name in enumerate(labels):
        for a, axis in enumerate("XYZ"):
            table[f"{name}.{axis}"] = xyz[:, m, a] / 1000.0  # metres
    pd.DataFrame(table).to_csv(tmp_path / "m.csv", index=False)
    frame = pd.DataFrame(table)
    frame[["A1", "A2", "A3"]] = frame[["hand_top.X", "hand_top.Y", "hand_top.Z"]] * 1000.0
    frame.to_csv(tmp_path / "m2.csv", index=False)
    out = _run(
        runner,
        tmp_path,
        (
            "    - {kind: csv_markers, path: m.csv, units: m, time_column: time, markers: [hand_top, thumb_tip],"
            " pattern: '{marker}.{axis}', axes: [X, Y, Z], name: pat}\n"
            "    - {kind: csv_markers, path: m2.csv, units: mm, rate_hz: 50, columns: {top: [A1, A2, A3]}}\n"
        ),
    )
    markers = out["markers"]
    first = markers[markers["subject"] == "m"]
    assert len(first) == 50
    np.testing.assert_allclose(first["thumb_tip_x"], xyz[:, 4, 0] / 1000.0, rtol=1e-6)
    second = markers[markers["subject"] == "m2"]
    np.testing.assert_allclose(second["top_z"], xyz[:, 0, 2] / 1000.0, rtol=1e-6)
    assert out["trials"]["rate_hz"].tolist() == pytest.approx([50.0, 50.0])


def test_fixed_interval_segmentation_like_the_12_s_protocol(tmp_path, runner):
    labels, xyz = hand_markers(3700, 100.0)  # 37 s at 100 Hz: three whole 12 s intervals
    write_qualisys_tsv(tmp_path / "s.tsv", labels, xyz)
    out = _run(
        runner,
        tmp_path,
        (
            "    - kind: qualisys_tsv\n      path: s.tsv\n      subject: ED\n"
            "      segmentation: {kind: fixed, interval_s: 12, objects: [mug, pen, ball]}\n"
        ),
    )
    trials = out["trials"]
    assert trials["object"].tolist() == ["mug", "pen", "ball"]
    assert trials["n_frames"].tolist() == [1200, 1200, 1200]
    assert trials["start_s"].tolist() == pytest.approx([0.0, 12.0, 24.0])
    markers = out["markers"]
    assert markers.groupby("trial")["frame"].max().tolist() == [1199] * 3
    np.testing.assert_allclose(
        markers.loc[markers["trial"] == 2, "hand_top_x"].iloc[0], xyz[1200, 0, 0] / 1000, atol=1e-6
    )


def test_trials_table_segmentation(tmp_path, runner):
    labels, xyz = hand_markers(1000, 100.0)
    write_qualisys_tsv(tmp_path / "s.tsv", labels, xyz)
    pd.DataFrame(
        {
            "start_s": [5.0, 1.0],
            "end_s": [7.5, 2.0],
            "label": ["tripod", "medium_wrap"],
            "object": ["pen", "bottle"],
        }
    ).to_csv(tmp_path / "t.csv", index=False)
    out = _run(
        runner,
        tmp_path,
        ("    - {kind: qualisys_tsv, path: s.tsv, segmentation: {kind: table, path: t.csv}}\n"),
    )
    trials = out["trials"]
    assert trials["label"].tolist() == ["medium_wrap", "tripod"]  # in time order
    assert trials["n_frames"].tolist() == [100, 250]


@pytest.mark.parametrize("fmt", ["csv", "parquet", "mat"])
def test_joint_angle_tables_in_degrees_become_radians(tmp_path, runner, fmt):
    rng = np.random.default_rng(0)
    degrees = rng.uniform(0, 90, (40, 2))
    if fmt == "mat":
        scipy.io.savemat(tmp_path / "g.mat", {"angles": degrees})
        source = (
            "    - {kind: joint_angles, path: g.mat, variable: angles, units: deg, rate_hz: 60,"
            " columns: [index_mcp_flex, index_pip_flex]}\n"
        )
    else:
        frame = pd.DataFrame(
            {
                "subj": ["a"] * 20 + ["b"] * 20,
                "rep": [1] * 10 + [2] * 10 + [1] * 20,
                "MCP2": degrees[:, 0],
                "PIP2": degrees[:, 1],
                "grasp": ["power"] * 40,
            }
        )
        name = f"g.{fmt}"
        frame.to_csv(tmp_path / name, index=False) if fmt == "csv" else frame.to_parquet(tmp_path / name)
        source = (
            f"    - {{kind: joint_angles, path: {name}, units: deg, rate_hz: 60, subject_column: subj,"
            " trial_column: rep, label_column: grasp, columns: {MCP2: index_mcp_flex, PIP2: index_pip_flex}}\n"
        )
    out = _run(runner, tmp_path, source)
    angles = out["joint_angles"]
    np.testing.assert_allclose(angles[["index_mcp_flex", "index_pip_flex"]].to_numpy(), np.deg2rad(degrees))
    trials = out["trials"]
    if fmt == "mat":
        assert len(trials) == 1
    else:
        assert trials[["subject", "trial", "n_frames"]].values.tolist() == [
            ["a", 1, 10],
            ["a", 2, 10],
            ["b", 1, 20],
        ]
        assert set(trials["label"]) == {"power"}


@pytest.mark.parametrize(
    ("values", "units", "joint", "message"),
    [
        (
            [1.0, 2.0],
            "deg",
            "index_mpc_flex",
            "'index_mpc_flex' is not a graspflow joint name (hint: did you mean 'index_mcp_flex'?)",
        ),
        ([10.0, 85.0], "rad", "index_mcp_flex", "are degrees declared as radians?"),
    ],
    ids=["unknown_joint_name", "degrees_declared_as_radians"],
)
def test_joint_angle_table_mistakes_are_one_line(tmp_path, runner, values, units, joint, message):
    pd.DataFrame({"a": values}).to_csv(tmp_path / "g.csv", index=False)
    config = tmp_path / "c.yaml"
    config.write_text(
        f"run_dir: {tmp_path}/run\ningest:\n  sources:\n"
        f"    - {{kind: joint_angles, path: g.csv, units: {units}, columns: {{a: {joint}}}}}\n"
    )
    result = runner.invoke(app, ["run", str(config)])
    assert result.exit_code == 2 and message in result.stderr


def test_a_c3d_file_written_byte_by_byte_reads_back(tmp_path):
    """A float C3D file written after the C3D User Guide by graspflow's tests, not by ezc3d, reads back to
    its coordinates (float32: within 1e-5 mm), labels, rate and units."""
    from tests.recordings import write_c3d_bytes

    labels, xyz = hand_markers(40)
    write_c3d_bytes(tmp_path / "raw.c3d", labels, xyz, 100.0)
    recording = read_c3d(tmp_path / "raw.c3d")
    assert recording.labels == tuple(labels) and recording.rate_hz == 100.0
    np.testing.assert_allclose(recording.positions_m * 1000.0, xyz, rtol=0, atol=1e-5)
    np.testing.assert_allclose(recording.time_s, np.arange(40) / 100.0, rtol=0, atol=1e-12)  # from frame 1
