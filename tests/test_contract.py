"""The stage contract: declared inputs order and check the stages, every output is committed at once,
staleness sees figures and files, one run at a time per run folder."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

from graspflow.errors import ArtifactError
from graspflow.io.artifacts import read_provenance, read_table
from graspflow.io.commit import COMMIT_RECORD, read_commit
from graspflow.io.hashing import _FILE_HASHES
from tests import toy_stage
from tests.conftest import REPO, hand_markers, write_qualisys_tsv


@pytest.fixture
def project(tmp_path):
    labels, xyz = hand_markers()
    write_qualisys_tsv(tmp_path / "a.tsv", labels, xyz)
    return tmp_path


def _config(root, toy: str = "{}", ingest: bool = True):
    text = f"run_dir: {root}/run\ntoy: {toy}\n"
    if ingest:
        text += "ingest:\n  sources:\n    - {kind: qualisys_tsv, path: a.tsv, subject: ED}\n"
    path = root / "c.yaml"
    path.write_text(text)
    return path


def _run(path):
    _FILE_HASHES.clear()  # each run is a fresh process in real use
    return {e.stage: e for e in toy_stage.run_all(path)}


def _snapshot(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_new_stage_is_ordered_by_its_inputs_hashed_and_skipped(project):
    config = toy_stage.load_config(_config(project), toy_stage.Config)
    assert toy_stage.PIPELINE.order(config) == ["ingest", "toy"]  # registered first, runs second
    first = _run(project / "c.yaml")
    assert first["ingest"].ran and first["toy"].ran and first["toy"].rows == {"counts": 1}
    toy = project / "run" / "toy"
    trials = project / "run" / "ingest" / "trials.parquet"
    provenance = read_provenance(toy / "counts.parquet")
    assert list(provenance["inputs"]) == [str(trials)]
    assert set(provenance["files"]) == {"figures/bars.png", "notes/scale.txt"}
    record = read_commit(toy)
    assert set(record["outputs"]) == {"counts.parquet", "figures/bars.png", "notes/scale.txt"}
    assert record["summary"] == ["1 trials"]
    again = _run(project / "c.yaml")
    assert not again["ingest"].ran and not again["toy"].ran
    _config(project, toy="{scale: 2}")
    third = _run(project / "c.yaml")
    assert not third["ingest"].ran and third["toy"].reason == "its config section changed"
    assert read_table(toy / "counts.parquet")["frames"].iloc[0] == 400


def test_a_figure_or_file_deleted_or_edited_makes_its_stage_stale(project):
    _run(_config(project))
    figure = project / "run" / "toy" / "figures" / "bars.png"
    figure.unlink()
    assert _run(project / "c.yaml")["toy"].reason == "output figures/bars.png is missing"
    figure.write_bytes(figure.read_bytes()[:-10])
    assert _run(project / "c.yaml")["toy"].reason == "output figures/bars.png changed since it was written"
    notes = project / "run" / "toy" / "notes" / "scale.txt"
    notes.write_text("3\n")
    assert _run(project / "c.yaml")["toy"].reason == "output notes/scale.txt changed since it was written"
    assert notes.read_text() == "1\n"


def test_outputs_no_longer_produced_are_pruned(project):
    _run(_config(project))
    stale = project / "run" / "toy" / "figures" / "old.png"
    record = read_commit(project / "run" / "toy")
    record["outputs"]["figures/old.png"] = "0" * 64
    stale.write_bytes(b"an old figure")
    (project / "run" / "toy" / COMMIT_RECORD).write_text(__import__("json").dumps(record))
    _run(_config(project, toy="{scale: 3}"))
    assert not stale.exists() and (project / "run" / "toy" / "figures" / "bars.png").exists()


def test_a_missing_required_input_is_reported_before_any_stage_runs(project):
    path = _config(project, ingest=False)
    with pytest.raises(ArtifactError) as caught:
        _run(path)
    line = caught.value.one_line()
    assert line.startswith(f"{project}/run/ingest/trials.parquet: not found (the toy stage needs it")
    assert "the config has no 'ingest:' section" in line and line.endswith("(hint: run the ingest stage first)")
    assert not (project / "run" / "toy").exists()


def test_an_input_that_changes_while_the_stage_runs_commits_nothing(project):
    _run(_config(project))
    before = _snapshot(project / "run" / "toy")
    _config(project, toy="{scale: 5, touch_input: true}")
    with pytest.raises(ArtifactError, match=r"trials\.parquet: changed while the toy stage ran; nothing was written"):
        _run(project / "c.yaml")
    assert _snapshot(project / "run" / "toy") == before


def _start(project, flag_dir=None):
    env = dict(os.environ, PYTHONPATH=str(REPO), MPLBACKEND="Agg")
    if flag_dir is not None:
        env["GRASPFLOW_TOY_FLAG"] = str(flag_dir)
    return subprocess.Popen(
        [sys.executable, "-m", "tests.toy_stage", str(project / "c.yaml")],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_a_stage_killed_while_drawing_leaves_tables_figures_and_files_byte_identical(project):
    _run(_config(project))
    folder = project / "run" / "toy"
    before = _snapshot(folder)
    _config(project, toy="{scale: 7}")
    (project / "die").touch()
    proc = _start(project, flag_dir=project)
    assert proc.wait(timeout=120) == -9, proc.stderr.read()  # killed by SIGKILL inside the figure function
    after = _snapshot(folder)
    assert {k: v for k, v in after.items() if not k.startswith(".staging-")} == before
    assert any(k.startswith(".staging-") and k.endswith("notes/scale.txt") for k in after)  # died mid-stage
    (project / "die").unlink()
    assert _run(project / "c.yaml")["toy"].ran  # the next run clears the leftover staging folder
    assert not any(p.name.startswith(".staging-") for p in folder.iterdir())
    assert read_table(folder / "counts.parquet")["frames"].iloc[0] == 1400


def test_two_runs_on_one_run_folder_do_not_interleave(project):
    release = project / "release"
    _config(project, toy=f"{{hold_until: {release}}}")
    first = _start(project)
    deadline = time.monotonic() + 120
    while not release.with_suffix(".started").exists():
        assert first.poll() is None and time.monotonic() < deadline, first.stderr.read()
        time.sleep(0.02)
    with pytest.raises(ArtifactError) as caught:
        _run(project / "c.yaml")
    assert f"{project}/run: in use by another graspflow run (pid {first.pid})" in caught.value.one_line()
    assert not (project / "run" / "toy").exists() or not (project / "run" / "toy" / COMMIT_RECORD).exists()
    release.touch()
    out, err = first.communicate(timeout=120)
    assert first.returncode == 0, err
    assert out.split("\n")[:2] == ["ingest ran", "toy ran"]
    assert _run(project / "c.yaml")["toy"].ran is False


def test_a_stage_that_reads_an_undeclared_artifact_fails_the_run(project):
    """A stage reading another stage's table it did not declare: the run stops with one line naming the file and
    the stage, and the stage commits nothing (the tests run with GRASPFLOW_CHECK_READS=1)."""
    from graspflow.errors import ArtifactError
    from graspflow.io.artifacts import read_table
    from graspflow.pipeline.contract import Outputs, Stage, StageResult
    from graspflow.pipeline.runner import Pipeline

    def sneaky(ctx):
        read_table(ctx.folders["ingest"] / "trials.parquet")  # declared nothing
        return StageResult({})

    config = toy_stage.load_config(_config(project), toy_stage.Config)
    toy_stage.PIPELINE.run(config, ["ingest"])
    stage = Stage(name="toy", code_version="1", section=toy_stage.ToyConfig, reads=lambda c: [],
                  writes=Outputs(tables=()), run=sneaky)  # fmt: skip
    pipeline = Pipeline([toy_stage.PIPELINE.stages["ingest"], stage])
    with pytest.raises(ArtifactError, match=r"trials\.parquet: the toy stage read it without declaring it as an input"):
        pipeline.run(config, ["toy"])
    assert not [p for p in (config.run_dir / "toy").rglob("*") if p.is_file()]
