"""graspflow run decides staleness from provenance hashes, like make / dvc repro; inspect prints provenance."""

from __future__ import annotations

import json

import pytest

from graspflow.io.hashing import _FILE_HASHES
from stages.main import app
from tests.conftest import hand_markers, write_qualisys_tsv


@pytest.fixture
def project(tmp_path):
    labels, xyz = hand_markers()
    write_qualisys_tsv(tmp_path / "a.tsv", labels, xyz)
    config = tmp_path / "exp.yaml"
    config.write_text("ingest:\n  sources:\n    - {kind: qualisys_tsv, path: a.tsv, subject: ED}\n")
    return tmp_path, config


def _run(runner, config, *args):
    _FILE_HASHES.clear()  # each CLI call is a fresh process in real use
    result = runner.invoke(app, ["run", str(config), *args])
    assert result.exit_code == 0, result.output
    return result.stderr


def test_second_run_does_nothing_and_says_so(project, runner, monkeypatch):
    root, config = project
    monkeypatch.chdir(root)
    first = _run(runner, config)
    assert "ingest: ran (no artifacts yet)" in first
    artifact = root / "runs" / "exp" / "ingest" / "markers.parquet"
    stamp = artifact.stat().st_mtime_ns
    second = _run(runner, config)
    assert "ingest: up to date" in second and "nothing to do" in second
    assert artifact.stat().st_mtime_ns == stamp


def test_reformatting_the_config_reruns_nothing_but_a_value_change_does(project, runner, monkeypatch):
    root, config = project
    monkeypatch.chdir(root)
    _run(runner, config)
    config.write_text(
        "# comment\ningest:\n  sources:\n    - subject: ED\n      path: a.tsv\n      kind: qualisys_tsv\n"
    )
    assert "ingest: up to date" in _run(runner, config)
    config.write_text("ingest:\n  sources:\n    - {kind: qualisys_tsv, path: a.tsv, subject: VB}\n")
    assert "ingest: ran (its config section changed)" in _run(runner, config)
    config.write_text("seed: 4\ningest:\n  sources:\n    - {kind: qualisys_tsv, path: a.tsv, subject: VB}\n")
    assert "ingest: ran (its config section changed)" in _run(runner, config)


def test_changed_input_file_reruns(project, runner, monkeypatch):
    root, config = project
    monkeypatch.chdir(root)
    _run(runner, config)
    labels, xyz = hand_markers(seed=1)
    write_qualisys_tsv(root / "a.tsv", labels, xyz)
    assert f"ingest: ran (input {root / 'a.tsv'} changed)" in _run(runner, config)


def test_missing_or_foreign_artifact_reruns(project, runner, monkeypatch):
    root, config = project
    monkeypatch.chdir(root)
    _run(runner, config)
    (root / "runs" / "exp" / "ingest" / "trials.parquet").unlink()
    assert "ingest: ran (artifact trials.parquet is missing)" in _run(runner, config)
    assert "ingest: ran (forced)" in _run(runner, config, "--force")


def test_stage_selection_options(project, runner, monkeypatch):
    root, config = project
    monkeypatch.chdir(root)
    assert "ingest: ran" in _run(runner, config, "--only", "ingest")
    assert "ingest: up to date" in _run(runner, config, "--until", "ingest")
    for args, message in [
        (["--only", "fitt"], "--only fitt: unknown stage"),
        (["--until", "reprot"], "--until reprot: unknown stage"),
    ]:
        result = runner.invoke(app, ["run", str(config), *args])
        assert result.exit_code == 2 and message in result.stderr


def test_inspect_prints_schema_rows_and_provenance(project, runner, monkeypatch):
    root, config = project
    monkeypatch.chdir(root)
    _run(runner, config)
    artifact = root / "runs" / "exp" / "ingest" / "markers.parquet"
    result = runner.invoke(app, ["inspect", str(artifact)])
    assert result.exit_code == 0
    assert "200 rows" in result.stdout and "hand_top_x" in result.stdout and "stage: ingest" in result.stdout
    result = runner.invoke(app, ["inspect", str(artifact), "--json"])
    info = json.loads(result.stdout)
    assert info["rows"] == 200
    prov = info["provenance"]
    assert prov["stage"] == "ingest" and prov["seed"] == 0 and len(prov["config_sha256"]) == 64
    assert list(prov["inputs"]) == [str(root / "a.tsv")]
    assert prov["columns"]["hand_top_x"]["unit"] == "m"
