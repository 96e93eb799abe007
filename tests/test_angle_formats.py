"""Joint-angle and marker formats other labs export, each read through ingest from a small file written by
an independent writer (scipy.io, h5py, numpy, the formats' documented text layouts), and one bad file each."""

from __future__ import annotations

import h5py
import numpy as np
import pandas as pd
import pytest
import scipy.io

from graspflow.io.artifacts import read_provenance, read_table
from graspflow.io.opensim import read_trc
from stages.main import app
from tests.recordings import write_bvh, write_mot, write_trc

JOINTS = ["index_mcp_flex", "index_pip_flex", "middle_mcp_flex"]


def _ingest(runner, tmp_path, source: str):
    """Run ingest on one source (YAML flow mapping); return (exit code, stderr, joint_angles or None)."""
    config = tmp_path / "c.yaml"
    config.write_text(f"run_dir: {tmp_path / 'run'}\ningest:\n  sources:\n    - {{{source}}}\n")
    result = runner.invoke(app, ["run", str(config)])
    table = tmp_path / "run" / "ingest" / "joint_angles.parquet"
    return result.exit_code, result.stderr, read_table(table) if table.exists() and result.exit_code == 0 else None


def _bad(runner, tmp_path, source: str, message: str):
    code, stderr, _ = _ingest(runner, tmp_path, source)
    lines = stderr.strip().splitlines()
    assert code == 2 and len(lines) == 1, stderr
    assert message in lines[0], lines[0]
    assert not (tmp_path / "run" / "ingest" / "joint_angles.parquet").exists()


def _ingest_trials(runner, tmp_path, source: str, arrays) -> pd.DataFrame:
    """Ingest one source and check that its trials, in order, are ``arrays`` (degrees) to 1e-9."""
    code, stderr, table = _ingest(runner, tmp_path, source)
    assert code == 0, stderr
    trials = _by_trial(table)
    assert len(trials) == len(arrays)
    for got, want in zip(trials, arrays, strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    return table


def _angles(rng, *shape):
    return rng.uniform(0.0, 60.0, shape)


def _by_trial(table: pd.DataFrame) -> list[np.ndarray]:
    return [np.rad2deg(g[JOINTS].to_numpy()) for _, g in table.groupby(["subject", "trial"], sort=True)]


# --- MATLAB ----------------------------------------------------------------------------------------------
def test_mat_array_of_any_rank_with_named_axes(tmp_path, runner):
    rng = np.random.default_rng(0)
    data = _angles(rng, 3, 40, 2)  # joints x frames x subjects, as a lab's script saved it
    scipy.io.savemat(tmp_path / "glove.mat", {"data": data})
    code, stderr, table = _ingest(
        runner,
        tmp_path,
        f"kind: joint_angles, path: glove.mat, units: deg, variable: data, axes: [joint, frame, subject], "
        f"subjects: [anna, ben], rate_hz: 50, columns: {JOINTS}",
    )
    assert code == 0, stderr
    assert sorted(table.subject.unique()) == ["anna", "ben"]
    for k, subject in enumerate(("anna", "ben")):
        mine = table[table.subject == subject]
        np.testing.assert_allclose(np.rad2deg(mine[JOINTS].to_numpy()), data[:, :, k].T, rtol=0, atol=1e-9)
        np.testing.assert_allclose(mine.time_s.to_numpy(), np.arange(40) / 50.0, atol=1e-12)


def test_mat_struct_array_of_trials_with_labels(tmp_path, runner):
    rng = np.random.default_rng(1)
    trials = np.zeros((3,), dtype=[("angles", "O"), ("object", "O"), ("grasp", "O")])
    arrays = [_angles(rng, n, 3) for n in (30, 25, 41)]
    for k, (array, obj, grasp) in enumerate(
        zip(arrays, ("mug", "ball", "pen"), ("wrap", "sphere", "tripod"), strict=True)
    ):
        trials[k] = (array, obj, grasp)
    scipy.io.savemat(tmp_path / "session.mat", {"session": {"trials": trials, "rate": 100.0}})
    _ingest_trials(
        runner,
        tmp_path,
        "kind: joint_angles, path: session.mat, units: deg, variable: session.trials, field: angles, "
        f"object_field: object, label_field: grasp, subject: s1, rate_hz: 100, columns: {JOINTS}",
        arrays,
    )
    trials_table = read_table(tmp_path / "run" / "ingest" / "trials.parquet")
    assert list(trials_table.object) == ["mug", "ball", "pen"]
    assert list(trials_table.label) == ["wrap", "sphere", "tripod"]


def _write_mat73(path, write) -> None:
    """A MATLAB v7.3 file as MATLAB writes it: HDF5 behind a 512-byte text header, arrays stored transposed
    (column-major), cell arrays as object references into #refs#."""
    with h5py.File(path, "w", userblock_size=512) as f:
        write(f)
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Tue Dec 15 2026 HDF5 schema 1.00 ."
    with open(path, "r+b") as fh:
        fh.write(header.ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02" + b"IM")


def test_mat_v73_cell_array_of_trials(tmp_path, runner):
    rng = np.random.default_rng(2)
    arrays = [_angles(rng, n, 3) for n in (20, 33)]

    def write(f):
        refs = f.create_group("#refs#")
        handles = []
        for k, array in enumerate(arrays):
            data = refs.create_dataset(f"t{k}", data=array.T)
            data.attrs["MATLAB_class"] = np.bytes_("double")
            handles.append(data.ref)
        cell = f.create_dataset("trials", data=np.array(handles, dtype=h5py.ref_dtype).reshape(len(arrays), 1))
        cell.attrs["MATLAB_class"] = np.bytes_("cell")

    _write_mat73(tmp_path / "v73.mat", write)
    _ingest_trials(
        runner, tmp_path, f"kind: joint_angles, path: v73.mat, units: deg, variable: trials, columns: {JOINTS}", arrays
    )


def test_mat_v73_struct_array_of_trials(tmp_path, runner):
    """A v7.3 struct array: a group whose fields hold one object reference per element."""
    rng = np.random.default_rng(9)
    arrays = [_angles(rng, n, 3) for n in (15, 22)]
    objects = ["mug", "pen"]

    def write(f):
        refs = f.create_group("#refs#")
        trials = f.create_group("trials")
        trials.attrs["MATLAB_class"] = np.bytes_("struct")
        angle_refs, object_refs = [], []
        for k, (array, name) in enumerate(zip(arrays, objects, strict=True)):
            data = refs.create_dataset(f"a{k}", data=array.T)
            data.attrs["MATLAB_class"] = np.bytes_("double")
            angle_refs.append(data.ref)
            text = refs.create_dataset(f"o{k}", data=np.array([ord(c) for c in name], dtype=np.uint16)[:, None])
            text.attrs["MATLAB_class"] = np.bytes_("char")
            object_refs.append(text.ref)
        trials.create_dataset("angles", data=np.array(angle_refs, dtype=h5py.ref_dtype)[:, None])
        trials.create_dataset("object", data=np.array(object_refs, dtype=h5py.ref_dtype)[:, None])

    _write_mat73(tmp_path / "s73.mat", write)
    _ingest_trials(
        runner,
        tmp_path,
        f"kind: joint_angles, path: s73.mat, units: deg, variable: trials, field: angles, object_field: object, "
        f"rate_hz: 100, columns: {JOINTS}",
        arrays,
    )
    assert list(read_table(tmp_path / "run" / "ingest" / "trials.parquet").object) == objects


def test_mat_with_the_wrong_number_of_axes_is_one_line(tmp_path, runner):
    scipy.io.savemat(tmp_path / "g.mat", {"data": np.zeros((10, 3, 2))})
    _bad(
        runner,
        tmp_path,
        f"kind: joint_angles, path: g.mat, units: deg, variable: data, columns: {JOINTS}",
        "g.mat: 'data' has 3 dimension(s) (10, 3, 2) but axes names 2: ['frame', 'joint']",
    )


def test_corrupt_mat_file_is_one_line(tmp_path, runner):
    (tmp_path / "g.mat").write_bytes(b"MATLAB 5.0 MAT-file" + b"\x00" * 40)
    _bad(runner, tmp_path, f"kind: joint_angles, path: g.mat, units: deg, variable: x, columns: {JOINTS}", "g.mat: ")


# --- numpy, delimited text ----------------------------------------------------------------------------
def test_npz_named_arrays_trials_first(tmp_path, runner):
    rng = np.random.default_rng(3)
    data = _angles(rng, 4, 25, 3)  # trials x frames x joints
    np.savez(tmp_path / "glove.npz", angles=data, time=np.arange(25) / 60.0)
    _ingest_trials(
        runner,
        tmp_path,
        f"kind: joint_angles, path: glove.npz, units: deg, variable: angles, axes: [trial, frame, joint], "
        f"rate_hz: 60, columns: {JOINTS}",
        data,
    )


def test_npz_without_the_array_is_one_line(tmp_path, runner):
    np.savez(tmp_path / "g.npz", other=np.zeros((5, 3)))
    _bad(
        runner,
        tmp_path,
        f"kind: joint_angles, path: g.npz, units: deg, variable: angles, columns: {JOINTS}",
        "g.npz: no array 'angles' in the .npz file (hint: it holds other)",
    )


def test_headerless_text_by_column_index_with_scale_and_offset(tmp_path, runner):
    rng = np.random.default_rng(4)
    raw = rng.integers(0, 1000, (50, 3)).astype(float)
    ticks = np.arange(50)
    with open(tmp_path / "glove.txt", "w") as fh:
        for tick, row in zip(ticks, raw, strict=True):
            fh.write(f"{tick}  {tick / 100:.2f}\t" + " ".join(f"{v:g}" for v in row) + "\n")
    code, stderr, table = _ingest(
        runner,
        tmp_path,
        "kind: joint_angles, path: glove.txt, header: false, units: deg, time_column: 1, "
        "columns: {2: index_mcp_flex, 3: index_pip_flex, 4: middle_mcp_flex}, "
        "scale: {index_mcp_flex: 0.09, index_pip_flex: 0.1, middle_mcp_flex: -0.08}, offset: {middle_mcp_flex: 80}",
    )
    assert code == 0, stderr
    want = raw * [0.09, 0.1, -0.08] + [0.0, 0.0, 80.0]
    np.testing.assert_allclose(np.rad2deg(table[JOINTS].to_numpy()), want, rtol=0, atol=1e-9)
    np.testing.assert_allclose(table.time_s, ticks / 100, atol=1e-12)


def test_column_index_beyond_the_file_is_one_line(tmp_path, runner):
    (tmp_path / "g.txt").write_text("0 0.0 1 2\n1 0.01 1 2\n")
    _bad(
        runner,
        tmp_path,
        "kind: joint_angles, path: g.txt, header: false, units: deg, columns: {2: index_mcp_flex, 7: index_pip_flex}",
        "g.txt: column index(es) 7 named in the config are not in the file (hint: the file has 4 columns",
    )


@pytest.mark.parametrize(
    ("units", "values", "peak", "hint"),
    [
        # raw 0-1000 counts declared as degrees: the hint asks for a calibration, not for units: deg again
        (
            "deg",
            range(100, 1000, 50),
            "950 deg",
            "raw sensor values need scale/offset, or sensors with a calibration table",
        ),
        ("rad", range(10, 90, 5), "85 rad", "are degrees declared as radians? set units: deg for this source"),
    ],
)
def test_implausible_angles_get_the_hint_that_fits_the_declared_units(tmp_path, runner, units, values, peak, hint):
    (tmp_path / "g.csv").write_text("a,b\n" + "\n".join(f"{v},{v / 2}" for v in values))
    _bad(
        runner,
        tmp_path,
        f"kind: joint_angles, path: g.csv, units: {units}, columns: {{a: index_mcp_flex, b: index_pip_flex}}",
        f"angles up to {peak} are not joint angles (hint: {hint})",
    )


# --- OpenSim ------------------------------------------------------------------------------------------
def test_opensim_mot_joint_angles_in_the_units_its_header_states(tmp_path, runner):
    rng = np.random.default_rng(5)
    time = np.arange(30) / 120.0
    values = np.column_stack([time, _angles(rng, 30, 2)])
    write_mot(tmp_path / "ik.mot", ["time", "mcp2_flexion", "pip2_flexion"], values)
    code, stderr, table = _ingest(
        runner,
        tmp_path,
        "kind: joint_angles, path: ik.mot, columns: {mcp2_flexion: index_mcp_flex, pip2_flexion: index_pip_flex}",
    )
    assert code == 0, stderr
    np.testing.assert_allclose(np.rad2deg(table[JOINTS[:2]].to_numpy()), values[:, 1:], rtol=0, atol=1e-9)
    np.testing.assert_allclose(table.time_s, time, atol=1e-9)


def test_mot_units_against_its_header_is_one_line(tmp_path, runner):
    write_mot(tmp_path / "ik.mot", ["time", "a"], np.array([[0.0, 0.1], [0.01, 0.2]]), in_degrees="no")
    _bad(
        runner,
        tmp_path,
        "kind: joint_angles, path: ik.mot, units: deg, columns: {a: index_mcp_flex}",
        "ik.mot: units: deg but the header says inDegrees=no (hint: remove units: the .mot header states them)",
    )


def test_opensim_trc_markers_with_gaps(tmp_path, runner):
    rng = np.random.default_rng(6)
    names = ["wrist_r", "index_tip", "thumb_tip"]
    xyz = rng.uniform(-100, 100, (40, 3, 3)) + np.array([0.0, 0.0, 900.0])
    hidden = np.zeros((40, 3), dtype=bool)
    hidden[10:14, 1] = True
    write_trc(tmp_path / "hand.trc", names, xyz, 100.0, hidden)
    recording = read_trc(tmp_path / "hand.trc")
    want = np.where(hidden[:, :, None], np.nan, xyz / 1000.0)
    np.testing.assert_allclose(recording.positions_m, want, rtol=0, atol=1e-9)
    assert recording.labels == tuple(names) and recording.rate_hz == 100.0
    config = tmp_path / "c.yaml"
    config.write_text(f"run_dir: {tmp_path / 'run'}\ningest:\n  sources:\n    - {{kind: trc, path: hand.trc}}\n")
    result = runner.invoke(app, ["run", str(config), "-q"])
    assert result.exit_code == 0, result.stderr
    markers = read_table(tmp_path / "run" / "ingest" / "markers.parquet")
    np.testing.assert_allclose(markers["index_tip_x"], want[:, 1, 0], rtol=0, atol=1e-6)  # float32 table


def test_trc_with_a_wrong_marker_count_is_one_line(tmp_path, runner):
    write_trc(tmp_path / "h.trc", ["a", "b"], np.ones((3, 2, 3)), 100.0, np.zeros((3, 2), dtype=bool))
    text = (tmp_path / "h.trc").read_text().replace("\t3\t2\tmm", "\t3\t5\tmm")
    (tmp_path / "h.trc").write_text(text)
    config = tmp_path / "c.yaml"
    config.write_text(f"run_dir: {tmp_path / 'run'}\ningest:\n  sources:\n    - {{kind: trc, path: h.trc}}\n")
    result = runner.invoke(app, ["run", str(config)])
    assert result.exit_code == 2
    assert result.stderr.strip() == f"error: {tmp_path / 'h.trc'}: the header names 2 markers but NumMarkers is 5"


# --- BVH ----------------------------------------------------------------------------------------------
def test_bvh_rotation_channels_as_joint_angles(tmp_path, runner):
    rng = np.random.default_rng(7)
    frames = rng.uniform(-30.0, 80.0, (25, 12))
    write_bvh(tmp_path / "take.bvh", frames, 1 / 90)
    code, stderr, table = _ingest(
        runner,
        tmp_path,
        "kind: joint_angles, path: take.bvh, "
        "columns: {RightHandIndex1.Xrotation: index_mcp_flex, RightHandIndex2.Xrotation: index_pip_flex, "
        "RightHandIndex1.Zrotation: index_mcp_abd}, scale: {index_mcp_abd: -1}",
    )
    assert code == 0, stderr
    got = np.rad2deg(table[["index_mcp_flex", "index_pip_flex", "index_mcp_abd"]].to_numpy())
    np.testing.assert_allclose(got, np.column_stack([frames[:, 7], frames[:, 10], -frames[:, 6]]), atol=1e-9)
    np.testing.assert_allclose(table.time_s, np.arange(25) / 90, atol=1e-12)


def test_truncated_bvh_is_one_line(tmp_path, runner):
    write_bvh(tmp_path / "t.bvh", np.zeros((5, 12)), 0.01)
    (tmp_path / "t.bvh").write_text((tmp_path / "t.bvh").read_text().rsplit("\n", 3)[0] + "\n")
    _bad(
        runner,
        tmp_path,
        "kind: joint_angles, path: t.bvh, columns: {RightHandIndex1.Xrotation: index_mcp_flex}",
        "t.bvh: ",
    )


# --- calibration of raw sensor counts -------------------------------------------------------------------
def test_calibration_with_cross_coupled_sensors(tmp_path, runner):
    """angle = sum of gain * (count - offset) over a joint's rows: per subject, and rows for all subjects."""
    rng = np.random.default_rng(8)
    counts = rng.integers(20, 230, (60, 3)).astype(float)
    pd.DataFrame(counts, columns=["s0", "s1", "s2"]).assign(t=np.arange(60) / 100).to_csv(tmp_path / "g.csv")
    pd.DataFrame(
        [
            ("G1", "thumb_cmc_flex", "roll", 0.55, 61.0),
            ("G1", "thumb_cmc_abd", "abduction", 0.62, 58.0),
            ("G1", "thumb_cmc_abd", "roll", -0.3 * 0.55, 61.0),  # the abduction sensor also bends with the roll
            ("", "index_mcp_flex", "index", 0.6, 60.0),
        ],
        columns=["subject", "joint", "sensor", "gain", "offset"],
    ).to_csv(tmp_path / "calibration.csv", index=False)
    code, stderr, table = _ingest(
        runner,
        tmp_path,
        "kind: joint_angles, path: g.csv, subject: G1, units: deg, time_column: t, "
        "sensors: {s0: roll, s1: abduction, s2: index}, calibration: calibration.csv",
    )
    assert code == 0, stderr
    roll, abduction, index = counts.T
    want = np.column_stack(
        [0.55 * (roll - 61.0), 0.62 * (abduction - 58.0) - 0.3 * 0.55 * (roll - 61.0), 0.6 * (index - 60.0)]
    )
    got = np.rad2deg(table[["thumb_cmc_flex", "thumb_cmc_abd", "index_mcp_flex"]].to_numpy())
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    trials = read_table(tmp_path / "run" / "ingest" / "trials.parquet")
    assert trials.joints.iloc[0] == "thumb_cmc_flex,thumb_cmc_abd,index_mcp_flex"
    assert read_provenance(tmp_path / "run" / "ingest" / "joint_angles.parquet")["extra"]["joint_sets"] == {
        "g.csv": ["thumb_cmc_flex", "thumb_cmc_abd", "index_mcp_flex"]
    }


def test_calibration_naming_an_absent_sensor_is_one_line(tmp_path, runner):
    (tmp_path / "g.csv").write_text("s0,s1\n1,2\n3,4\n")
    (tmp_path / "cal.csv").write_text("joint,sensor,gain,offset\nindex_mcp_flex,s0,0.5,0\nindex_pip_flex,s9,0.5,0\n")
    _bad(
        runner,
        tmp_path,
        "kind: joint_angles, path: g.csv, units: deg, rate_hz: 100, sensors: {s0: s0, s1: s1}, calibration: cal.csv",
        "cal.csv: calibration sensor(s) s9 are not among the source's sensors (hint: the source names: s0, s1)",
    )


# --- gaps -----------------------------------------------------------------------------------------------
def test_gaps_are_interpolated_or_split_and_reported(tmp_path, runner):
    t = np.arange(100) / 100.0
    a = np.linspace(0.0, 50.0, 100)
    b = 40.0 + 10.0 * np.sin(t)
    a[20:23] = np.nan  # short: interpolated
    b[50:80] = np.nan  # long: the trial is split there
    b[:2] = np.nan  # at the start: no neighbour before it, its frames go
    pd.DataFrame({"t": t, "a": a, "b": b}).to_csv(tmp_path / "g.csv", index=False)
    config = tmp_path / "c.yaml"
    config.write_text(
        f"run_dir: {tmp_path / 'run'}\ningest:\n  sources:\n    - {{kind: joint_angles, path: g.csv, units: deg, "
        "time_column: t, columns: {a: index_mcp_flex, b: index_pip_flex}, gaps: {max_frames: 5}}\n"
    )
    result = runner.invoke(app, ["run", str(config)])
    assert result.exit_code == 0, result.stderr
    assert (
        "gaps: 1 gap(s) of up to 5 frames interpolated (index_mcp_flex 1); 2 longer or end gap(s) "
        "(index_pip_flex 2): 32 frames removed, 1 more trial(s) from splitting" in result.stderr
    )
    table = read_table(tmp_path / "run" / "ingest" / "joint_angles.parquet")
    assert table[JOINTS[:2]].notna().all().all()
    first, second = (g for _, g in table.groupby("trial"))
    np.testing.assert_allclose(first.time_s, t[2:50], atol=1e-12)
    np.testing.assert_allclose(second.time_s, t[80:], atol=1e-12)
    np.testing.assert_allclose(np.rad2deg(first.index_mcp_flex), np.linspace(0.0, 50.0, 100)[2:50], atol=1e-9)


def test_gaps_dropped_instead_of_split(tmp_path):
    from graspflow.ingest.gaps import fill_gaps

    values = np.column_stack([np.arange(20.0), np.arange(20.0)])
    values[5:12, 1] = np.nan
    filled, pieces, report = fill_gaps(values, ["a", "b"], 3, "drop")
    assert len(pieces) == 1 and list(pieces[0]) == [*range(5), *range(12, 20)]
    assert report.long == {"b": 1} and report.frames_removed == 7 and report.extra_pieces == 0
    filled, pieces, report = fill_gaps(values, ["a", "b"], 7, "drop")
    np.testing.assert_allclose(filled[:, 1], np.arange(20.0))  # a 7-frame gap of a straight line
    assert report.interpolated == {"b": 1} and not report.long


def test_mat_v73_without_the_variable_is_one_line(tmp_path, runner):
    def write(f):
        data = f.create_dataset("glove_deg", data=np.zeros((3, 10)))
        data.attrs["MATLAB_class"] = np.bytes_("double")

    _write_mat73(tmp_path / "v73.mat", write)
    _bad(
        runner,
        tmp_path,
        f"kind: joint_angles, path: v73.mat, units: deg, variable: angles, columns: {JOINTS}",
        "v73.mat: no variable 'angles' in the MATLAB file (hint: the file holds glove_deg)",
    )


def test_inspect_shows_the_joint_set_of_each_source(tmp_path, runner):
    (tmp_path / "g.csv").write_text("t,a,b\n0,10,20\n0.01,11,21\n0.02,12,22\n")
    code, stderr, _ = _ingest(
        runner,
        tmp_path,
        "kind: joint_angles, name: glove, path: g.csv, units: deg, time_column: t, "
        "columns: {a: index_mcp_flex, b: wrist_flex}",
    )
    assert code == 0, stderr
    result = runner.invoke(app, ["inspect", str(tmp_path / "run" / "ingest" / "joint_angles.parquet")])
    assert result.exit_code == 0
    assert "  joint set of glove (2): index_mcp_flex, wrist_flex" in result.stdout
