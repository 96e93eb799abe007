"""Every bad input: one clear line naming the file and the problem, exit 2, no artifact written or replaced."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.io

from graspflow.io.c3d import write_c3d
from stages.main import app
from tests.conftest import hand_markers, write_qualisys_tsv


def _write_c3d_fixture(path, n_frames=50, **changes):
    labels, xyz = hand_markers(n_frames)
    write_c3d(path, labels, xyz / 1000.0, 480.0)
    return path


def _truncated_c3d(tmp):
    data = _write_c3d_fixture(tmp / "full.c3d", 400).read_bytes()
    (tmp / "bad.c3d").write_bytes(data[: len(data) * 2 // 3])
    return "kind: c3d", "bad.c3d", r"bad\.c3d: truncated C3D file: the header declares 400 frames"


def _not_c3d(tmp):
    (tmp / "bad.c3d").write_text("this is a text file, not C3D\n")
    return "kind: c3d", "bad.c3d", r"bad\.c3d: not a C3D file or truncated"


def _zero_frames(tmp):
    import ezc3d

    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [480.0]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = ("a", "b")
    c3d["data"]["points"] = np.zeros((4, 2, 0))
    del c3d["data"]["rotations"]
    c3d.write(str(tmp / "bad.c3d"))
    return "kind: c3d", "bad.c3d", r"bad\.c3d: the C3D file has zero frames"


def _unknown_marker(tmp):
    _write_c3d_fixture(tmp / "bad.c3d")
    return (
        "kind: c3d, markers: [hand_top, index_tpi]",
        "bad.c3d",
        r"bad\.c3d: marker\(s\) index_tpi named in the config are not in the file.*did you mean 'index_tip'",
    )


def _marker_never_seen(tmp):
    labels, xyz = hand_markers()
    xyz[:, 2] = np.nan
    write_qualisys_tsv(tmp / "bad.tsv", labels, xyz)
    return "kind: qualisys_tsv", "bad.tsv", r"bad\.tsv: marker hand_right is missing \(NaN\) in every frame"


def _tsv_with_time(tmp, frame: int, copied_from: int) -> None:
    """A Qualisys export whose time stamp at ``frame`` repeats the one at ``copied_from``."""
    labels, xyz = hand_markers()
    time = np.arange(len(xyz)) / 100.0
    time[frame] = time[copied_from]
    write_qualisys_tsv(tmp / "bad.tsv", labels, xyz, time=time)


def _tsv_time_backwards(tmp):
    _tsv_with_time(tmp, 120, 118)
    return "kind: qualisys_tsv", "bad.tsv", r"bad\.tsv: non-monotonic time stamp at frame 120"


def _tsv_time_duplicate(tmp):
    _tsv_with_time(tmp, 51, 50)
    return "kind: qualisys_tsv", "bad.tsv", r"bad\.tsv: duplicate time stamp at frame 51"


def _csv_time_backwards(tmp):
    _, xyz = hand_markers(20)
    rows = ["t,a_x,a_y,a_z"] + [
        f"{t},{x},{y},{z}" for t, (x, y, z) in zip([0, 1, 2, 1.5, *range(3, 19)], xyz[:, 0], strict=True)
    ]
    (tmp / "bad.csv").write_text("\n".join(rows) + "\n")
    return (
        "kind: csv_markers, units: mm, time_column: t, columns: {a: [a_x, a_y, a_z]}",
        "bad.csv",
        r"bad\.csv: non-monotonic time stamp at frame 3",
    )


def _mm_as_m(tmp):
    labels, xyz = hand_markers()
    write_qualisys_tsv(tmp / "bad.tsv", labels, xyz)
    return (
        "kind: qualisys_tsv, units: m",
        "bad.tsv",
        r"bad\.tsv: implausible hand size: the markers span .* m .*millimetres declared as metres",
    )


def _no_valid_hand(tmp):
    hands = [{"valid": False, "joints": [[0, 0, 0]] * 21, "moving": False}] * 2
    (tmp / "full7_use_mug.json").write_text(json.dumps({"hands": hands}))
    return "kind: contactpose", "full7_use_mug.json", r"full7_use_mug\.json: no valid hand in this grasp"


def _joints_not_21x3(tmp):
    hands = [{"valid": False, "joints": []}, {"valid": True, "joints": [[0.01 * i, 0, 0] for i in range(20)]}]
    (tmp / "full7_use_mug.json").write_text(json.dumps({"hands": hands}))
    return (
        "kind: contactpose",
        "full7_use_mug.json",
        r"full7_use_mug\.json: right hand joints have shape \(20, 3\), expected \(21, 3\)",
    )


def _mat_without_variable(tmp):
    scipy.io.savemat(tmp / "glove.mat", {"angles_deg": np.zeros((10, 2))})
    return (
        "kind: joint_angles, units: deg, variable: angles, rate_hz: 100, columns: [index_mcp_flex, index_pip_flex]",
        "glove.mat",
        r"glove\.mat: no variable 'angles' in the MATLAB file \(hint: the file holds angles_deg\)",
    )


def _tsv_zero_rate(tmp):
    labels, xyz = hand_markers()
    write_qualisys_tsv(tmp / "bad.tsv", labels, xyz, rate_hz=0.0, time=np.zeros(len(xyz)), frame_time_columns=False)
    return "kind: qualisys_tsv", "bad.tsv", r"bad\.tsv: the header's FREQUENCY is 0, expected a positive frame rate"


def _c3d_repeated_label(tmp):
    labels, xyz = hand_markers(50)
    write_c3d(tmp / "bad.c3d", [labels[0], *labels[:-1]], xyz / 1000.0, 480.0)
    return "kind: c3d", "bad.c3d", r"bad\.c3d: marker label 'hand_top' is used by markers 1, 2"


def _c3d_corrupt_coordinate(tmp):
    labels, xyz = hand_markers(50)
    xyz[17, 3, 2] = 1e30  # mm: 1e27 m
    write_c3d(tmp / "bad.c3d", labels, xyz / 1000.0, 480.0)
    return "kind: c3d", "bad.c3d", r"bad\.c3d: marker index_tip is 1e\+27 m from the origin at frame 17"


def _trial_before_the_recording(tmp):
    labels, xyz = hand_markers()
    write_qualisys_tsv(tmp / "bad.tsv", labels, xyz)
    (tmp / "trials.csv").write_text("start_s,end_s\n-5,1.0\n")
    return (
        "kind: qualisys_tsv, segmentation: {kind: table, path: trials.csv}",
        "bad.tsv",
        r"trials\.csv: row 1: a trial starts at -5 s, before bad\.tsv starts at 0 s",
    )


def _valid_as_a_string(tmp):
    joints = [[0.02 * (i % 5), 0.03 * (i // 5), 0.4] for i in range(21)]
    hands = [{"valid": False, "joints": []}, {"valid": "false", "joints": joints}]
    (tmp / "full7_use_mug.json").write_text(json.dumps({"hands": hands}))
    return (
        "kind: contactpose",
        "full7_use_mug.json",
        r"full7_use_mug\.json: the right hand's 'valid' is \"false\", expected true or false",
    )


def _icub_encoder_not_a_number(tmp):
    from graspflow.io.icub import write_icub_grasp

    encoders = np.linspace([20, 80, 10, 0, 15, 12, 15, 8, 0], [21, 82, 25, 50, 40, 70, 40, 60, 85], 5)
    encoders[3, 4] = np.nan
    write_icub_grasp(tmp / "cuboid_1.txt", encoders, np.full((5, 5, 12), 250.0))
    return (
        "kind: icub_grasp",
        "cuboid_1.txt",
        r"cuboid_1\.txt: encoder value nan of index_mcp_flex at time slice 3 is outside -360\.\.360",
    )


def _npz_cut(tmp):
    np.savez(tmp / "glove.npz", angles=np.zeros((50, 2)))
    data = (tmp / "glove.npz").read_bytes()
    (tmp / "glove.npz").write_bytes(data[: len(data) // 2])
    return (
        "kind: joint_angles, units: deg, variable: angles, rate_hz: 100, columns: [index_mcp_flex, index_pip_flex]",
        "glove.npz",
        r"glove\.npz: not a readable \.npz file",
    )


def _mat_complex(tmp):
    scipy.io.savemat(tmp / "glove.mat", {"angles": np.zeros((10, 2)) + 1j})
    return (
        "kind: joint_angles, units: deg, variable: angles, rate_hz: 100, columns: [index_mcp_flex, index_pip_flex]",
        "glove.mat",
        r"glove\.mat: 'angles' is a complex128 array, expected real numbers",
    )


def _c3d_that_crashes_ezc3d(tmp):
    from tests.recordings import write_c3d_bytes

    labels, xyz = hand_markers(40)
    write_c3d_bytes(tmp / "bad.c3d", labels, xyz, 100.0, analog_scales=0)  # ezc3d dies of SIGSEGV on it
    return "kind: c3d", "bad.c3d", r"bad\.c3d: ezc3d crashed reading this C3D file \(exit -11\)"


CASES = [
    _truncated_c3d,
    _not_c3d,
    _zero_frames,
    _unknown_marker,
    _marker_never_seen,
    _tsv_time_backwards,
    _tsv_time_duplicate,
    _csv_time_backwards,
    _mm_as_m,
    _no_valid_hand,
    _joints_not_21x3,
    _mat_without_variable,
    _tsv_zero_rate,
    _c3d_repeated_label,
    _c3d_corrupt_coordinate,
    _trial_before_the_recording,
    _valid_as_a_string,
    _icub_encoder_not_a_number,
    _npz_cut,
    _mat_complex,
    _c3d_that_crashes_ezc3d,
]


@pytest.fixture
def previous_run(tmp_path, runner):
    """A good ingest run whose artifacts every bad run must leave byte for byte as they are."""
    labels, xyz = hand_markers()
    write_qualisys_tsv(tmp_path / "good.tsv", labels, xyz)
    config = tmp_path / "good.yaml"
    config.write_text(
        f"run_dir: {tmp_path / 'run'}\ningest:\n  sources:\n    - {{kind: qualisys_tsv, path: good.tsv}}\n"
    )
    result = runner.invoke(app, ["run", str(config), "-q"])
    assert result.exit_code == 0, result.output
    out = tmp_path / "run" / "ingest"
    return {p.name: p.read_bytes() for p in out.iterdir()}


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.__name__.strip("_"))
def test_bad_input_one_line_exit_2_nothing_replaced(case, tmp_path, runner, previous_run):
    fields, filename, message = case(tmp_path)
    config = tmp_path / "bad.yaml"
    config.write_text(f"run_dir: {tmp_path / 'run'}\ningest:\n  sources:\n    - {{{fields}, path: {filename}}}\n")
    result = runner.invoke(app, ["run", str(config), "-q"])
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    assert __import__("re").search(message, lines[0]), lines[0]
    out = tmp_path / "run" / "ingest"
    assert {p.name: p.read_bytes() for p in out.iterdir()} == previous_run


def test_config_with_unknown_key(tmp_path, runner, previous_run):
    config = tmp_path / "bad.yaml"
    config.write_text(
        f"run_dir: {tmp_path / 'run'}\ningest:\n  sources:\n    - {{kind: qualisys_tsv, path: good.tsv, subjet: a}}\n"
    )
    result = runner.invoke(app, ["run", str(config)])
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        f"error: {config}: ingest.sources[0].subjet: unknown key 'subjet' (hint: did you mean 'subject'?)"
    )


def test_output_folder_not_writable(tmp_path, runner):
    labels, xyz = hand_markers()
    write_qualisys_tsv(tmp_path / "good.tsv", labels, xyz)
    (tmp_path / "occupied").write_text("a file where the run folder should be")
    config = tmp_path / "c.yaml"
    config.write_text(
        f"run_dir: {tmp_path / 'occupied' / 'run'}\ningest:\n  sources:\n    - {{kind: qualisys_tsv, path: good.tsv}}\n"
    )
    result = runner.invoke(app, ["run", str(config)])
    assert result.exit_code == 2
    line = result.stderr.strip()
    assert "\n" not in line and "output folder is not writable" in line and "occupied/run" in line


def test_console_script_exit_code_and_no_traceback(tmp_path):
    """The installed command, not just the in-process app: exit 2, one line, no traceback."""
    import shutil
    import subprocess

    exe = shutil.which("grasp-ingest") or str(
        __import__("pathlib").Path(__import__("sys").executable).parent / "grasp-ingest"
    )
    config = tmp_path / "c.yaml"
    config.write_text("ingest:\n  sources:\n    - {kind: c3d, path: missing.c3d}\n")
    proc = subprocess.run([exe, str(config)], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "Traceback" not in proc.stderr
    assert "missing.c3d: not found (an input of the ingest stage)" in proc.stderr
