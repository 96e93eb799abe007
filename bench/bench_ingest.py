"""Ingest and artifact-store figures."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from bench.harness import Figure, benchmark, best_of, figure
from graspflow.io.artifacts import Provenance, Table
from graspflow.io.commit import write_tables
from graspflow.io.markers import check_markers
from graspflow.io.qualisys import read_qualisys_header, read_qualisys_tsv


def _smooth_markers(n_frames: int, n_markers: int, rate_hz: float, seed: int = 0) -> np.ndarray:
    """Marker trajectories in mm that move like a hand (smooth, correlated), with 0.5 mm noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames)[:, None] / rate_hz
    phases = rng.uniform(0, 2 * np.pi, (1, n_markers * 3))
    slow = 40 * np.sin(0.5 * t + phases) + 10 * np.sin(3.1 * t + 2 * phases)
    base = rng.uniform(-100, 100, (1, n_markers * 3))
    return (base + slow + rng.normal(0, 0.5, slow.shape)).reshape(n_frames, n_markers, 3)


def _write_tsv(path: Path, xyz: np.ndarray, rate_hz: float) -> None:
    n, m, _ = xyz.shape
    labels = [f"m{i:02d}" for i in range(m)]
    header = [
        f"NO_OF_FRAMES\t{n}",
        f"NO_OF_MARKERS\t{m}",
        f"FREQUENCY\t{rate_hz:g}",
        "MARKER_NAMES\t" + "\t".join(labels),
        "Frame\tTime\t" + "\t".join(f"{label} {a}" for label in labels for a in "XYZ"),
    ]
    body = np.column_stack([np.arange(1, n + 1), np.arange(n) / rate_hz, xyz.reshape(n, -1)])
    with open(path, "w") as stream:
        stream.write("\n".join(header) + "\n")
        np.savetxt(stream, body, fmt="%.3f", delimiter="\t")


@benchmark
def ingest_qualisys() -> list[Figure]:
    """Reading and validating a Qualisys TSV vs a bare pandas parse of the same numbers."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "rec.tsv"
        _write_tsv(path, _smooth_markers(60_000, 21, 100.0), 100.0)

        def graspflow_read():
            check_markers(read_qualisys_tsv(path), "auto")

        _, _, skip = read_qualisys_header(path)
        ours = best_of(graspflow_read)
        bare = best_of(lambda: pd.read_csv(path, sep="\t", header=None, skiprows=skip))
    frames_per_s = 60_000 / ours
    return [
        figure(
            "ingest_qualisys_frames_per_s",
            frames_per_s,
            "frames/s",
            higher_is_better=True,
            baseline="pandas.read_csv of the same TSV body (no parsing of the header, no checks)",
            baseline_value=60_000 / bare,
            notes="60,000 frames x 21 markers",
        )
    ]


@benchmark
def artifact_markers_size() -> list[Figure]:
    """Bytes of a markers artifact (zstd + byte-stream-split) vs pandas.to_parquet defaults."""
    n, m = 480_000, 25  # 1000 s at 480 Hz, the marker count of the eigenspaces paper
    xyz = (_smooth_markers(n, m, 480.0) / 1000.0).astype(np.float32)
    frame = pd.DataFrame({f"m{i:02d}_{a}": xyz[:, i, k] for i in range(m) for k, a in enumerate("xyz")})
    frame.insert(0, "frame", np.arange(n, dtype=np.int64))
    with tempfile.TemporaryDirectory() as folder:
        prov = Provenance("bench", "0", "1", "0" * 64, {}, ("markers",))
        write_tables(folder, {"markers": Table(frame)}, prov)
        ours = (Path(folder) / "markers.parquet").stat().st_size
        frame.to_parquet(Path(folder) / "plain.parquet")
        plain = (Path(folder) / "plain.parquet").stat().st_size
    return [
        figure(
            "artifact_markers_bytes_per_frame",
            ours / n,
            "bytes/frame",
            higher_is_better=False,
            baseline="pandas.DataFrame.to_parquet defaults (snappy, dictionary)",
            baseline_value=plain / n,
            notes=f"{n} frames x {m} markers float32",
        )
    ]
