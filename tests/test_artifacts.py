"""The artifact store: encodings, provenance, all-or-nothing writes, a writer killed mid-write."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from graspflow.errors import ArtifactError
from graspflow.io import artifacts
from graspflow.io.artifacts import Column, Provenance, Table, read_provenance, read_table
from graspflow.io.commit import write_tables


def _prov(outputs, **kw):
    base = dict(
        stage="ingest",
        graspflow_version="0",
        code_version="1",
        config_sha256="c" * 64,
        inputs={"a.tsv": "f" * 64},
        outputs=tuple(outputs),
        seed=3,
    )
    base.update(kw)
    return Provenance(**base)


def _frame(n=1000, value=0.0):
    return pd.DataFrame(
        {
            "subject": ["s1"] * n,
            "trial": np.arange(n, dtype=np.int64),
            "m_x": np.full(n, value, np.float32),
            "angle": np.linspace(0, 1, n),
        }
    )


def test_roundtrip_keeps_dtypes_values_and_provenance(tmp_path):
    frame = _frame()
    write_tables(tmp_path, {"markers": Table(frame, {"m_x": Column("m", "marker x")})}, _prov(["markers"]))
    back = read_table(tmp_path / "markers.parquet")
    pd.testing.assert_frame_equal(back, frame, check_dtype=False)
    assert back["m_x"].dtype == np.float32 and back["angle"].dtype == np.float64
    prov = read_provenance(tmp_path / "markers.parquet")
    assert prov["stage"] == "ingest" and prov["seed"] == 3 and prov["table"] == "markers"
    assert prov["columns"]["m_x"] == {"unit": "m", "meaning": "marker x"}
    assert prov["inputs"] == {"a.tsv": "f" * 64}


def test_floats_use_byte_stream_split_and_zstd(tmp_path):
    write_tables(tmp_path, {"t": Table(_frame())}, _prov(["t"]))
    meta = pq.ParquetFile(tmp_path / "t.parquet").metadata.row_group(0)
    by_name = {meta.column(i).path_in_schema: meta.column(i) for i in range(meta.num_columns)}
    assert all(c.compression == "ZSTD" for c in by_name.values())
    assert "BYTE_STREAM_SPLIT" in by_name["m_x"].encodings
    assert "BYTE_STREAM_SPLIT" in by_name["angle"].encodings
    assert "BYTE_STREAM_SPLIT" not in by_name["trial"].encodings


def test_failure_in_second_table_leaves_previous_artifacts_untouched(tmp_path, monkeypatch):
    write_tables(tmp_path, {"a": Table(_frame(value=1.0)), "b": Table(_frame(value=1.0))}, _prov(["a", "b"]))
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    real = artifacts._write_parquet
    calls = []

    def failing(table, path):
        calls.append(path)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")
        real(table, path)

    monkeypatch.setattr(artifacts, "_write_parquet", failing)
    with pytest.raises(ArtifactError, match="No space left"):
        write_tables(tmp_path, {"a": Table(_frame(value=2.0)), "b": Table(_frame(value=2.0))}, _prov(["a", "b"]))
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert after == before  # same files, same bytes, no temporary left behind


def test_prune_removes_tables_an_earlier_run_wrote(tmp_path):
    write_tables(tmp_path, {"a": Table(_frame()), "b": Table(_frame())}, _prov(["a", "b"]))
    write_tables(tmp_path, {"a": Table(_frame())}, _prov(["a"]))
    assert sorted(p.name for p in tmp_path.glob("*.parquet")) == ["a.parquet"]


def test_unwritable_folder_is_a_user_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(ArtifactError, match="not writable"):
        write_tables(blocker / "ingest", {"a": Table(_frame())}, _prov(["a"]))


def test_unreadable_artifact_is_a_user_error(tmp_path):
    bad = tmp_path / "x.parquet"
    bad.write_bytes(b"PAR1 this is not parquet")
    with pytest.raises(ArtifactError, match="not a readable Parquet"):
        read_table(bad)


WRITER = textwrap.dedent("""
    import sys, numpy as np, pandas as pd
    from graspflow.io.artifacts import Provenance, Table
    from graspflow.io.commit import write_tables
    folder = sys.argv[1]
    prov = Provenance("ingest", "0", "1", "c", {}, ("big",))
    n = 3_000_000
    frame = pd.DataFrame({"v": np.random.default_rng(1).random(n), "w": np.arange(n, dtype=np.int64)})
    print("writing", flush=True)
    while True:
        write_tables(folder, {"big": Table(frame)}, prov)
""")


def test_killing_a_writer_mid_write_leaves_the_previous_artifact_readable(tmp_path):
    original = pd.DataFrame({"v": np.arange(10.0), "w": np.arange(10, dtype=np.int64)})
    write_tables(tmp_path, {"big": Table(original)}, _prov(["big"]))
    before = (tmp_path / "big.parquet").read_bytes()
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(tmp_path)], stdout=subprocess.PIPE)
    assert proc.stdout.readline().strip() == b"writing"
    # Kill while a temporary file is being written (it appears as soon as pyarrow opens it).
    deadline = time.monotonic() + 30
    while not list(tmp_path.glob(".staging-*/big.parquet")) and time.monotonic() < deadline:
        time.sleep(0.005)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert list(tmp_path.glob(".staging-*/big.parquet")), "the writer was not caught mid-write"
    current = (tmp_path / "big.parquet").read_bytes()
    frame = read_table(tmp_path / "big.parquet")
    # Either the untouched original or one complete new version: never a torn file.
    if current == before:
        pd.testing.assert_frame_equal(frame, original)
    else:
        assert len(frame) == 3_000_000 and frame["w"].iloc[-1] == 2_999_999
