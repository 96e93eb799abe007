"""Generate the lab's data sets into a folder, all or nothing, with a manifest of what was written.

Layout under ``out_dir``:

- ``mocap/<subject>_session<k>.c3d`` + ``mocap/<subject>_session<k>_trials.csv`` (start_s, end_s,
  object, label) and ``mocap/truth_angles.parquet``, ``mocap/subjects.parquet``;
- ``contactpose/full<p>_<intent>/<object>/annotations.json`` (ContactPose's own folder layout),
  ``contactpose/datapoints.json`` and ``contactpose/truth_angles.parquet``;
- ``icub/cuboid_<n>.txt`` (iCub Grasp Dataset format) and ``icub/truth.parquet``;
- ``cups/multimodal.parquet``: one row per grasp, modalities as flat float32 lists (shapes in the
  provenance ``extra``), object, grasp type and train/test split;
- ``lab_manifest.json``: config hash, seed, and every file with its size and sha256.

Each data set draws from its own random stream (``SeedSequence(seed).spawn``), so changing one data
set's parameters leaves the others' files identical.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

import graspflow
from graspflow.errors import ArtifactError
from graspflow.io.artifacts import Column, Provenance, Table, ensure_writable, write_tables
from graspflow.io.c3d import write_c3d
from graspflow.io.contactpose import write_contactpose_annotation, write_contactpose_index
from graspflow.io.hashing import sha256_file, sha256_value
from graspflow.io.icub import write_icub_grasp
from graspflow.lab.config import LabConfig
from graspflow.lab.contactpose import simulate_contactpose
from graspflow.lab.cups import simulate_cups
from graspflow.lab.icub import simulate_demonstrations
from graspflow.lab.mocap import sample_subject, select_objects, simulate_session

MANIFEST = "lab_manifest.json"
LAB_CODE_VERSION = "5"  # bump whenever the generated files change for the same config
_STREAMS = ("mocap", "contactpose", "icub", "cups")


def lab_config_sha256(cfg: LabConfig, seed: int) -> str:
    """Hash of what determines the lab's files (not where they go)."""
    return sha256_value(
        {"lab": cfg.model_dump(mode="json", exclude={"out_dir"}), "seed": seed, "code": LAB_CODE_VERSION}
    )


def lab_is_current(cfg: LabConfig, seed: int) -> str | None:
    """``None`` if ``out_dir`` holds this config's data, else why it must be generated."""
    manifest = cfg.out_dir / MANIFEST
    if not manifest.is_file():
        return "no lab data yet"
    try:
        record = json.loads(manifest.read_text())
    except (OSError, json.JSONDecodeError):
        return "its manifest is unreadable"
    if record.get("config_sha256") != lab_config_sha256(cfg, seed):
        return "the lab config changed"
    for name, info in record.get("files", {}).items():
        path = cfg.out_dir / name
        if not path.is_file() or path.stat().st_size != info["size"]:
            return f"{name} is missing or changed"
    return None


def _provenance(cfg: LabConfig, seed: int, outputs: tuple[str, ...]) -> Provenance:
    return Provenance("lab", graspflow.__version__, LAB_CODE_VERSION, lab_config_sha256(cfg, seed), {}, outputs, seed)


def _angle_columns(frame: pd.DataFrame) -> dict[str, Column]:
    from graspflow.hand.joints import all_known_joints

    known = set(all_known_joints())
    return {c: Column("rad", "true joint angle") for c in frame.columns if c in known}


def _write_mocap(cfg: LabConfig, seed: int, folder: Path, rng: np.random.Generator, log) -> None:
    spec = cfg.mocap
    objects = select_objects(spec.objects)
    truths, subjects = [], []
    for s in range(1, spec.subjects + 1):
        subject = sample_subject(f"S{s}", spec, rng)
        subjects.append({"subject": subject.name, "hand_length_m": subject.hand.hand_length_m})
        for session in range(1, spec.sessions + 1):
            recording = simulate_session(subject, session, objects, spec, rng)
            stem = f"{subject.name}_session{session}"
            write_c3d(folder / f"{stem}.c3d", list(recording.marker_names), recording.positions_m, spec.rate_hz)
            recording.trials.to_csv(folder / f"{stem}_trials.csv", index=False)
            truths.append(recording.truth)
            log(f"mocap {stem}: {recording.positions_m.shape[0]} frames x {len(recording.marker_names)} markers")
    truth = pd.concat(truths, ignore_index=True)
    columns = _angle_columns(truth) | {
        "time_s": Column("s", "time on the recording clock"),
        "c1": Column("", "family coordinate 1 (aperture)"),
        "c2": Column("", "family coordinate 2"),
        "forearm_pronation": Column("rad", "forearm rotation about x"),
        **{f"forearm_{a}": Column("m", "forearm origin") for a in "xyz"},
    }
    write_tables(
        folder,
        {"truth_angles": Table(truth, columns), "subjects": Table(pd.DataFrame(subjects))},
        _provenance(cfg, seed, ("truth_angles", "subjects")),
    )


def _write_contactpose(cfg: LabConfig, seed: int, folder: Path, rng: np.random.Generator, log) -> None:
    grasps, truth = simulate_contactpose(cfg.contactpose, rng)
    for g in grasps:
        path = folder / f"full{g.participant}_{g.intent}" / g.object / "annotations.json"
        write_contactpose_annotation(
            path, participant=g.participant, obj=g.object, intent=g.intent, hands=g.hands, with_moving=g.with_moving
        )
    write_contactpose_index(folder / "datapoints.json", [(g.participant, g.object, g.intent) for g in grasps])
    write_tables(
        folder, {"truth_angles": Table(truth, _angle_columns(truth))}, _provenance(cfg, seed, ("truth_angles",))
    )
    log(f"contactpose: {len(grasps)} grasps, {len(truth)} hands")


def _write_icub(cfg: LabConfig, seed: int, folder: Path, rng: np.random.Generator, log) -> None:
    demos = simulate_demonstrations(cfg.icub, rng)
    for demo in demos:
        write_icub_grasp(folder / f"cuboid_{demo.number}.txt", demo.encoders_deg, demo.taxels)
    truth = pd.concat([d.truth for d in demos], ignore_index=True)
    write_tables(folder, {"truth": Table(truth, _angle_columns(truth))}, _provenance(cfg, seed, ("truth",)))
    log(f"icub: {len(demos)} demonstrations of {', '.join(str(len(d.contact)) for d in demos)} samples")


def _write_cups(cfg: LabConfig, seed: int, folder: Path, rng: np.random.Generator, log) -> None:
    samples, shapes = simulate_cups(cfg.cups, rng)
    columns = {
        "depth": Column("m", "depth image, row-major, 0 = background"),
        "silhouette": Column("", "object silhouette, 1 = object"),
        "contact": Column("", "contact areas on the silhouette, 1 = touched"),
        "markers": Column("m", "27 hand markers x (x, y, z) in the cup frame"),
        "grasp_onehot": Column("", "grasp type one-hot (handle, above, side)"),
        "fingertips": Column("m", "touching fingertips x (x, y, z) in the cup frame"),
    }
    write_tables(
        folder,
        {"multimodal": Table(samples, columns, extra={"shapes": shapes})},
        _provenance(cfg, seed, ("multimodal",)),
    )
    log(
        f"cups: {len(samples)} samples of {samples['object'].nunique()} cups, "
        f"{(samples['split'] == 'test').sum()} in the test objects"
    )


_WRITERS: dict[str, Callable] = {
    "mocap": _write_mocap,
    "contactpose": _write_contactpose,
    "icub": _write_icub,
    "cups": _write_cups,
}


def generate_lab(cfg: LabConfig, seed: int, log: Callable[[str], None] = lambda _: None) -> dict:
    """Write every configured data set of ``cfg`` into ``cfg.out_dir`` and return the manifest.

    Everything is written into a temporary sibling folder first and swapped in at the end, so an
    interrupted run leaves the previous data set as it was.
    """
    out = cfg.out_dir
    ensure_writable(out.parent)
    staging = out.parent / f".{out.name}.tmp-{os.getpid()}"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    streams = dict(zip(_STREAMS, np.random.SeedSequence(seed).spawn(len(_STREAMS)), strict=True))
    started = time.perf_counter()
    try:
        for name, writer in _WRITERS.items():
            if getattr(cfg, name) is None:
                continue
            (staging / name).mkdir()
            writer(cfg, seed, staging / name, np.random.default_rng(streams[name]), log)
        files = {
            str(p.relative_to(staging)): {"size": p.stat().st_size, "sha256": sha256_file(p)}
            for p in sorted(staging.rglob("*"))
            if p.is_file()
        }
        manifest = {
            "config_sha256": lab_config_sha256(cfg, seed),
            "seed": seed,
            "graspflow_version": graspflow.__version__,
            "files": files,
        }
        (staging / MANIFEST).write_text(json.dumps(manifest, indent=1, sort_keys=True))
        previous = out.parent / f".{out.name}.old-{os.getpid()}"
        if out.exists():
            os.replace(out, previous)
        os.replace(staging, out)
        shutil.rmtree(previous, ignore_errors=True)
    except OSError as exc:
        shutil.rmtree(staging, ignore_errors=True)
        raise ArtifactError(f"{out}: cannot write the lab data ({exc.strerror or exc})") from exc
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    log(f"lab data written to {out} in {time.perf_counter() - started:.1f} s")
    return manifest
