"""Corrupted variants of every format graspflow reads, and hostile configs, through ``graspflow run``: each is
refused with one line and exit 2 and leaves no artifact, or is read into tables without impossible values.
Never a traceback, never a warning on the terminal (``tests/fuzz_inputs.py`` makes and runs the variants)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

import pytest

from tests.fuzz_inputs import REFUSED, build_cases

REPO = Path(__file__).resolve().parents[1]


def _outcomes(tmp_path: Path, seed: int, rounds: int) -> list[tuple[object, dict]]:
    cases = build_cases(tmp_path / "cases", seed, rounds)
    listed, results = tmp_path / "cases.json", tmp_path / "results.json"
    listed.write_text(json.dumps([asdict(c) for c in cases]))
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    done = subprocess.run(
        [sys.executable, "-m", "tests.fuzz_inputs", str(listed), str(results)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return list(zip(cases, json.loads(results.read_text()), strict=True))


def _problems(outcomes) -> list[str]:
    problems = []
    for case, out in outcomes:
        lines = out["stderr"].strip().splitlines()
        if out["traceback"] is not None:
            problems.append(f"{case.name}: traceback: {out['traceback'].strip().splitlines()[-1]}")
        elif out["exit_code"] == 2:
            if len(lines) != 1 or not lines[0].startswith("error: "):
                problems.append(f"{case.name}: {len(lines)} lines on stderr: {lines[:3]}")
            elif out["artifacts"]:
                problems.append(f"{case.name}: refused, but wrote {out['artifacts']}")
        elif out["exit_code"] == 0:
            if case.expect == REFUSED:
                problems.append(f"{case.name}: accepted")
            elif out["bad_values"]:
                problems.append(f"{case.name}: accepted with {out['bad_values']}")
            elif "Warning" in out["stderr"]:
                problems.append(f"{case.name}: accepted with a warning: {lines[:2]}")
        else:
            problems.append(f"{case.name}: exit {out['exit_code']}: {lines[-1:] or '(no output)'}")
    return problems


def test_no_corrupted_input_passes_in_silence_or_crashes(tmp_path):
    outcomes = _outcomes(tmp_path, seed=0, rounds=2)
    assert len(outcomes) > 120
    refused = sum(out["exit_code"] == 2 for _, out in outcomes)
    assert refused > 0.8 * len(outcomes)
    problems = _problems(outcomes)
    assert not problems, "\n".join(problems)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_more_corrupted_inputs(tmp_path, seed):
    problems = _problems(_outcomes(tmp_path, seed=seed, rounds=12))
    assert not problems, "\n".join(problems)
