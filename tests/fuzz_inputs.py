"""Corrupted recordings and configs for the fuzz test: each a variant of a small valid file, run through
``graspflow run`` in one subprocess (``python -m tests.fuzz_inputs cases.json results.json``).

A variant is either *refused*, when what was done to it is something no reader may accept (non-finite
values, bad rates and counts, duplicate labels, hostile YAML), or *refused or clean*, when the corruption
may happen to leave a valid file (a flipped byte inside a digit, a cut at a line end). A refusal is exit 2
with one line and no artifact; an accepted file must give tables with no infinite or impossible values.
"""

from __future__ import annotations

import json
import re
import sys
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import scipy.io

from graspflow.io.c3d import write_c3d
from graspflow.io.contactpose import write_contactpose_annotation
from graspflow.io.icub import write_icub_grasp
from tests.conftest import hand_markers, write_qualisys_tsv
from tests.recordings import write_bvh, write_mot, write_trc

REFUSED = "refused"
REFUSED_OR_CLEAN = "refused or clean"
JOINTS = ("index_mcp_flex", "index_pip_flex", "middle_mcp_flex")
MAX_COORDINATE_M = 100.0
MAX_ANGLE_RAD = 2 * np.pi


@dataclass(frozen=True)
class Case:
    name: str
    config: str
    run_dir: str
    expect: str


@dataclass(frozen=True)
class Outcome:
    name: str
    exit_code: int
    stderr: str
    traceback: str | None
    artifacts: list[str]
    bad_values: str | None


# --- valid files ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Format:
    """A valid file of one format and the config source that reads it (``{path}`` is filled in)."""

    name: str
    file: str
    write: Callable[[Path, np.random.Generator], None]
    source: str
    text: bool


def _markers(rng: np.random.Generator) -> tuple[list[str], np.ndarray]:
    return hand_markers(60, seed=int(rng.integers(1000)))


def _write_c3d(path: Path, rng) -> None:
    labels, xyz = _markers(rng)
    write_c3d(path, labels, xyz / 1000.0, 100.0)


def _write_tsv(path: Path, rng) -> None:
    write_qualisys_tsv(path, *_markers(rng))


def _write_marker_csv(path: Path, rng) -> None:
    labels, xyz = _markers(rng)
    frame = pd.DataFrame({"t": np.arange(len(xyz)) / 100.0})
    for m, label in enumerate(labels):
        for a, axis in enumerate("xyz"):
            frame[f"{label}_{axis}"] = xyz[:, m, a].round(3)
    frame.to_csv(path, index=False)


def _write_trc(path: Path, rng) -> None:
    labels, xyz = _markers(rng)
    write_trc(path, labels, xyz, 100.0, np.zeros(xyz.shape[:2], dtype=bool))


def _hand(rng) -> np.ndarray:
    """21 ContactPose keypoints of a plausible right hand (a wrist, then four points along each digit)."""
    digits = [np.array([np.cos(a), np.sin(a), 0.0]) for a in np.linspace(-0.6, 0.9, 5)]
    points = [np.zeros(3)] + [d * (0.03 + 0.025 * k) for d in digits for k in range(4)]
    return np.array(points) + np.array([0.1, 0.2, 0.5]) + rng.normal(0, 0.001, (21, 3))


def _write_contactpose(path: Path, rng) -> None:
    hands = [{"valid": False}, {"valid": True, "joints": _hand(rng), "moving": False}]
    write_contactpose_annotation(path, participant=1, obj="mug", intent="use", hands=hands, with_moving=True)


def _write_icub(path: Path, rng) -> None:
    encoders = np.linspace([20, 80, 10, 0, 15, 12, 15, 8, 0], [21, 82, 25, 50, 40, 70, 40, 60, 85], 12)
    taxels = np.full((12, 5, 12), 255.0) - rng.uniform(0, 40, (12, 5, 12)).round()
    write_icub_grasp(path, encoders, taxels)


def _angles(rng, n=60) -> np.ndarray:
    return rng.uniform(0.0, 60.0, (n, len(JOINTS)))


def _write_angle_csv(path: Path, rng) -> None:
    frame = pd.DataFrame(_angles(rng).round(4), columns=list(JOINTS))
    frame.insert(0, "time_s", np.arange(len(frame)) / 100.0)
    frame.to_csv(path, index=False)


def _write_mot_file(path: Path, rng) -> None:
    values = _angles(rng)
    write_mot(path, ["time", *JOINTS], np.column_stack([np.arange(len(values)) / 100.0, values]))


def _write_bvh_file(path: Path, rng) -> None:
    write_bvh(path, rng.uniform(-30.0, 80.0, (40, 12)), 1 / 90)


def _write_mat(path: Path, rng) -> None:
    scipy.io.savemat(path, {"angles": _angles(rng)})


def _write_npz(path: Path, rng) -> None:
    np.savez_compressed(path, angles=_angles(rng))


def _write_segmented_csv(path: Path, rng) -> None:
    _write_angle_csv(path.with_name("angles.csv"), rng)
    path.write_text("start_s,end_s,label\n0.0,0.2,grasp_a\n0.25,0.55,grasp_b\n")


def _write_parquet(path: Path, rng) -> None:
    frame = pd.DataFrame(_angles(rng), columns=list(JOINTS))
    frame.insert(0, "time_s", np.arange(len(frame)) / 100.0)
    frame.to_parquet(path)


GLOVE_SENSORS = ("s_a", "s_b", "s_c")


def _write_glove_log(path: Path, rng) -> None:
    """A data glove's headerless log (tick, time, raw counts) and its calibration table beside it."""
    counts = rng.integers(40, 200, (60, len(GLOVE_SENSORS)))
    rows = [f"{k} {k / 100:.2f} " + " ".join(map(str, c)) for k, c in enumerate(counts)]
    path.write_text("\n".join(rows) + "\n")
    lines = ["joint,sensor,gain,offset"] + [f"{j},{s},0.5,40" for j, s in zip(JOINTS, GLOVE_SENSORS, strict=True)]
    path.with_name("calibration.csv").write_text("\n".join(lines) + "\n")


def _write_glove_calibration(path: Path, rng) -> None:
    _write_glove_log(path.with_name("glove.txt"), rng)


def _write_contactpose_index(path: Path, rng) -> None:
    _write_contactpose(path.with_name("full1_use_mug.json"), rng)
    path.write_text(json.dumps({"use": {"mug": [1, 2]}, "handoff": {"mug": [1]}}))


GLOVE = (
    "kind: joint_angles, path: glove.txt, header: false, time_column: 1, units: deg, "
    "sensors: {2: s_a, 3: s_b, 4: s_c}, calibration: calibration.csv"
)
ANGLE_COLUMNS = "columns: {" + ", ".join(f"{j}: {j}" for j in JOINTS) + "}"
FORMATS = (
    Format("c3d", "rec.c3d", _write_c3d, "kind: c3d, path: {path}", False),
    Format("qualisys_tsv", "rec.tsv", _write_tsv, "kind: qualisys_tsv, path: {path}", True),
    Format(
        "marker_csv",
        "rec.csv",
        _write_marker_csv,
        "kind: csv_markers, path: {path}, units: mm, time_column: t, "
        "markers: [hand_top, hand_left, hand_right, index_tip, thumb_tip]",
        True,
    ),
    Format("trc", "rec.trc", _write_trc, "kind: trc, path: {path}", True),
    Format("contactpose", "full1_use_mug.json", _write_contactpose, "kind: contactpose, path: {path}", True),
    Format("icub", "cuboid_1.txt", _write_icub, "kind: icub_grasp, path: {path}", True),
    Format(
        "angle_csv",
        "angles.csv",
        _write_angle_csv,
        "kind: joint_angles, path: {path}, units: deg, time_column: time_s, " + ANGLE_COLUMNS,
        True,
    ),
    Format("mot", "ik.mot", _write_mot_file, "kind: joint_angles, path: {path}, " + ANGLE_COLUMNS, True),
    Format(
        "bvh",
        "take.bvh",
        _write_bvh_file,
        "kind: joint_angles, path: {path}, columns: {RightHandIndex1.Xrotation: index_mcp_flex, "
        "RightHandIndex2.Xrotation: index_pip_flex}",
        True,
    ),
    Format(
        "mat",
        "glove.mat",
        _write_mat,
        "kind: joint_angles, path: {path}, variable: angles, units: deg, rate_hz: 100, columns: " + str(list(JOINTS)),
        False,
    ),
    Format(
        "npz",
        "glove.npz",
        _write_npz,
        "kind: joint_angles, path: {path}, variable: angles, units: deg, rate_hz: 100, columns: " + str(list(JOINTS)),
        False,
    ),
    Format(
        "parquet",
        "angles.parquet",
        _write_parquet,
        "kind: joint_angles, path: {path}, units: deg, time_column: time_s, " + ANGLE_COLUMNS,
        False,
    ),
    Format("glove_log", "glove.txt", _write_glove_log, GLOVE, True),
    Format("glove_calibration", "calibration.csv", _write_glove_calibration, GLOVE, True),
    Format(
        "contactpose_index",
        "datapoints.json",
        _write_contactpose_index,
        "kind: contactpose, path: full1_use_mug.json, index: {path}",
        True,
    ),
    Format(
        "trials_table",
        "trials.csv",
        _write_segmented_csv,
        "kind: joint_angles, path: angles.csv, units: deg, time_column: time_s, "
        "segmentation: {kind: table, path: {path}}, " + ANGLE_COLUMNS,
        True,
    ),
)


# --- what is done to them -----------------------------------------------------------------------------
def _truncate(data: bytes, rng) -> bytes:
    return data[: int(len(data) * rng.uniform(0.05, 0.95))]


def _flip(data: bytes, rng) -> bytes:
    out = bytearray(data)
    for at in rng.integers(0, len(out), 8):
        out[at] ^= int(rng.integers(1, 256))
    return bytes(out)


def _empty(data: bytes, rng) -> bytes:
    return b""


def _garbage(data: bytes, rng) -> bytes:
    return rng.integers(0, 256, max(64, len(data) // 4), dtype=np.uint8).tobytes()


def _wrong_format(data: bytes, rng) -> bytes:
    if data.startswith(b"{"):
        return b"NO_OF_FRAMES\t3\nFREQUENCY\t100\n1\t2\t3\n"
    return b'{"hands": [], "frames": 3}\n'


BYTE_CORRUPTIONS = {
    "truncated": (_truncate, REFUSED_OR_CLEAN),
    "flipped": (_flip, REFUSED_OR_CLEAN),
    "empty": (_empty, REFUSED),
    "garbage": (_garbage, REFUSED),
    "wrong_format": (_wrong_format, REFUSED),
}


def _replace_number(text: str, rng, value: str, after_line: int) -> str:
    """``value`` in place of one number of the data (below ``after_line``), chosen by ``rng``."""
    lines = text.split("\n")
    spots = [
        (k, j)
        for k, line in enumerate(lines)
        if k >= after_line
        for j, token in enumerate(line.replace(",", "\t").split())
        if _is_number(token) and j > 0
    ]
    k, j = spots[int(rng.integers(len(spots)))]
    separator = "," if "," in lines[k] else ("\t" if "\t" in lines[k] else " ")
    tokens = lines[k].split(separator)
    numbers = [i for i, t in enumerate(tokens) if _is_number(t.strip())]
    tokens[numbers[min(j, len(numbers) - 1)]] = value
    lines[k] = separator.join(tokens)
    return "\n".join(lines)


NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def _is_number(token: str) -> bool:
    return NUMBER.fullmatch(token) is not None


# Where each text format's numbers start, and its header fields of rate and count.
DATA_START = {
    "qualisys_tsv": 12,
    "marker_csv": 1,
    "trc": 6,
    "icub": 1,
    "angle_csv": 1,
    "mot": 9,
    "bvh": 24,
    "trials_table": 1,
    "glove_log": 0,
    "glove_calibration": 1,
}
RATE_FIELDS = {  # the header field of the frame rate (the BVH's frame time), as a pattern
    "qualisys_tsv": r"FREQUENCY\t\S+",
    "trc": r"(?m)^100\t",
    "bvh": r"Frame Time: \S+",
}
RATE_TEXT = {"qualisys_tsv": "FREQUENCY\t{rate}", "trc": "{rate}\t", "bvh": "Frame Time: {rate}"}
COUNT_FIELDS = {
    "qualisys_tsv": ("NO_OF_FRAMES\t60", "NO_OF_FRAMES\t80"),
    "trc": ("\t60\t5\tmm", "\t80\t5\tmm"),
    "bvh": ("Frames: 40", "Frames: 50"),
}


def text_cases(fmt: Format, text: str, rng) -> dict[str, str]:
    """Named variants of a text file that no reader may accept."""
    cases = {}
    if fmt.name in DATA_START and fmt.name != "trials_table":
        for value in ("inf", "-inf", "1e308"):
            cases[f"value_{value}"] = _replace_number(text, rng, value, DATA_START[fmt.name])
    if fmt.name in RATE_FIELDS:
        for rate in ("0", "-100", "inf"):
            new = RATE_TEXT[fmt.name].format(rate=rate)
            cases[f"rate_{rate}"] = re.sub(RATE_FIELDS[fmt.name], lambda _, n=new: n, text, count=1)
    if fmt.name in COUNT_FIELDS:
        cases["count_wrong"] = text.replace(*COUNT_FIELDS[fmt.name], 1)
    if fmt.name == "qualisys_tsv":
        cases["duplicate_label"] = text.replace("\thand_left\t", "\thand_top\t", 1)
    if fmt.name == "trc":
        cases["duplicate_label"] = text.replace("hand_left", "hand_top", 1)
    if fmt.name == "contactpose":
        document = json.loads(text)
        for key, value in (("valid", "false"), ("valid", "true"), ("moving", "no")):
            variant = json.loads(text)
            variant["hands"][1][key] = value
            cases[f"{key}_string_{value}"] = json.dumps(variant)
        for value in (1e308, float("inf")):
            variant = json.loads(text)
            variant["hands"][1]["joints"][5][1] = value
            cases[f"joint_{value}"] = json.dumps(variant)
        document["hands"] = "both"
        cases["hands_not_a_list"] = json.dumps(document)
    if fmt.name == "icub":
        lines = text.split("\r\n")
        for value in ("nan", "inf", "1e308"):
            variant = list(lines)
            variant[8] = variant[8].replace(variant[8].split()[2], value, 1)
            cases[f"encoder_{value}"] = "\r\n".join(variant)
        variant = list(lines)
        variant[3] = variant[3].replace(variant[3].split()[0], "300.0", 1)
        cases["taxel_300"] = "\r\n".join(variant)
    if fmt.name == "contactpose_index":
        cases["participant_text"] = json.dumps({"use": {"mug": ["one"]}})
        cases["objects_a_list"] = json.dumps({"use": ["mug"]})
    if fmt.name == "trials_table":
        cases["header_only"] = "start_s,end_s,label\n"
        cases["starts_before_recording"] = "start_s,end_s,label\n-5.0,0.2,grasp_a\n"
        cases["end_before_start"] = "start_s,end_s,label\n0.3,0.2,grasp_a\n"
        cases["not_numbers"] = "start_s,end_s,label\nsoon,later,grasp_a\n"
    return cases


def array_cases(fmt: Format, path: Path, rng) -> dict[str, Callable[[Path], None]]:
    """Named writers of binary variants that no reader may accept."""
    cases: dict[str, Callable[[Path], None]] = {}
    if fmt.name == "c3d":
        labels, xyz = _markers(rng)

        def with_value(value):
            def write(p):
                bad = xyz.copy()
                bad[int(rng.integers(len(bad))), int(rng.integers(len(labels))), 1] = value
                write_c3d(p, labels, bad / 1000.0, 100.0)

            return write

        cases["value_inf"] = with_value(np.inf)
        cases["value_1e30mm"] = with_value(1e30)
        cases["duplicate_label"] = lambda p: write_c3d(p, [labels[0], *labels[:-1]], xyz / 1000.0, 100.0)
        cases["rate_negative"] = lambda p: write_c3d(p, labels, xyz / 1000.0, -100.0)
    if fmt.name in ("mat", "npz"):
        values = _angles(rng)

        def save(array):
            if fmt.name == "mat":
                return lambda p: scipy.io.savemat(p, {"angles": array})
            return lambda p: np.savez(p, angles=array)

        bad = values.copy()
        bad[7, 1] = np.inf
        cases["value_inf"] = save(bad)
        cases["complex"] = save(values + 1j)
        cases["text"] = save(np.array([["a", "b", "c"]] * 5))
    return cases


CONFIG_CASES = {
    "duplicate_section": "ingest:\n  sources: []\ningest:\n  sources: []\n",
    "deep_nesting": "ingest: " + "[" * 5000 + "]" * 5000 + "\n",
    "alias_bomb": "a: &a [x, x, x, x, x, x, x, x, x, x]\n"
    + "".join(f"{c}: &{c} [{', '.join([f'*{p}'] * 10)}]\n" for p, c in zip("abcdefg", "bcdefgh", strict=False))
    + "ingest: *h\n",
    "self_alias": "ingest: &s [*s]\n",
    "not_a_mapping": "- ingest\n- fit\n",
    "tabs": "ingest:\n\tsources: []\n",
    "binary": "\x00\x01\x02ingest\xff\n",
    "unknown_section": "ingestt: {}\n",
}


def build_cases(root: Path, seed: int, rounds: int) -> list[Case]:
    """Every variant, ``rounds`` draws of each random corruption, in folders under ``root``."""
    rng = np.random.default_rng(seed)
    cases = []

    def add(name: str, folder: Path, source: str, expect: str) -> None:
        config = folder / "config.yaml"
        run_dir = folder / "run"
        config.write_text(f"run_dir: {run_dir}\ningest:\n  sources:\n    - {{{source}}}\n")
        cases.append(Case(name, str(config), str(run_dir), expect))

    for fmt in FORMATS:
        good = root / fmt.name / "good"
        good.mkdir(parents=True)
        fmt.write(good / fmt.file, rng)
        data = (good / fmt.file).read_bytes()
        source = fmt.source.replace("{path}", fmt.file)
        variants: dict[str, tuple[Callable[[Path], None], str]] = {}
        for name, (corrupt, expect) in BYTE_CORRUPTIONS.items():
            for draw in range(rounds if expect == REFUSED_OR_CLEAN else 1):
                corrupted = corrupt(data, rng)
                variants[f"{name}_{draw}"] = (lambda p, b=corrupted: p.write_bytes(b), expect)
        if fmt.text:
            for name, text in text_cases(fmt, data.decode(), rng).items():
                variants[name] = (lambda p, t=text: p.write_bytes(t.encode()), REFUSED)
        for name, write in array_cases(fmt, good / fmt.file, rng).items():
            variants[name] = (write, REFUSED)
        for name, (write, expect) in variants.items():
            folder = root / fmt.name / name
            folder.mkdir()
            for companion in good.iterdir():  # the trials table's recording, for one
                if companion.name != fmt.file:
                    (folder / companion.name).write_bytes(companion.read_bytes())
            target = folder / fmt.file
            write(target)
            if fmt.name == "npz" and not target.exists():  # np.savez appends .npz only when it is missing
                target.with_suffix(".npz.npz").rename(target)
            add(f"{fmt.name}/{name}", folder, source, expect)
    for name, text in CONFIG_CASES.items():
        folder = root / "config" / name
        folder.mkdir(parents=True)
        config = folder / "config.yaml"
        config.write_bytes(text.encode("latin-1"))
        cases.append(Case(f"config/{name}", str(config), str(folder / "run"), REFUSED))
    return cases


# --- running them --------------------------------------------------------------------------------------
def _bad_values(run_dir: Path) -> str | None:
    """What an accepted run's tables hold that no recording can: infinite values, coordinates beyond any
    capture volume, joint angles beyond a turn."""
    from graspflow.io.artifacts import read_table

    for table in sorted(run_dir.glob("ingest/*.parquet")):
        frame = read_table(table)
        numbers = frame.select_dtypes("number")
        if np.isinf(numbers.to_numpy(np.float64)).any():
            return f"{table.name}: infinite values"
        coordinates = [c for c in numbers.columns if c.endswith(("_x", "_y", "_z"))]
        if coordinates and (numbers[coordinates].abs() > MAX_COORDINATE_M).any().any():
            return f"{table.name}: coordinates beyond {MAX_COORDINATE_M} m"
        if table.name == "joint_angles.parquet":
            joints = [c for c in numbers.columns if c.endswith(("_flex", "_abd", "_rot", "_opp"))]
            if (numbers[joints].abs() > MAX_ANGLE_RAD).any().any():
                return f"{table.name}: angles beyond a turn"
    return None


def run_case(case: Case) -> Outcome:
    import traceback

    from typer.testing import CliRunner

    from stages.main import app

    with warnings.catch_warnings():
        for category in (RuntimeWarning, UserWarning, FutureWarning):  # what Python shows a user by default
            warnings.simplefilter("always", category)
        result = CliRunner().invoke(app, ["run", case.config, "--quiet"])
    crashed = result.exception is not None and not isinstance(result.exception, SystemExit)
    trace = "".join(traceback.format_exception(result.exception)) if crashed else None
    run_dir = Path(case.run_dir)
    artifacts = sorted(str(p.relative_to(run_dir)) for p in run_dir.rglob("*.parquet")) if run_dir.exists() else []
    bad = _bad_values(run_dir) if result.exit_code == 0 else None
    return Outcome(case.name, result.exit_code, result.stderr, trace, artifacts, bad)


def main(cases_file: str, results_file: str) -> None:
    cases = [Case(**c) for c in json.loads(Path(cases_file).read_text())]
    outcomes = []
    for case in cases:
        print(case.name, file=sys.stderr, flush=True)  # a reader that kills the process is named by the last line
        outcomes.append(asdict(run_case(case)))
    Path(results_file).write_text(json.dumps(outcomes))


if __name__ == "__main__":
    main(*sys.argv[1:])
