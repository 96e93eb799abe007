"""The benchmark harness: every figure is measured against a baseline run in the same process.

A figure is a JSON file ``<out>/<name>.json`` with ``name, value, unit, higher_is_better, baseline,
baseline_value, ratio, python, date, notes, bar`` (``bar``: the value the project commits to, if any).
``ratio`` is how many times better graspflow is than the baseline (``value / baseline_value`` when
higher is better, the inverse otherwise), so that a ratio stays meaningful on a shared, noisy machine
where absolute seconds drift; accuracy figures use the same fields.
"""

from __future__ import annotations

import datetime as _dt
import json
import platform
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path


@dataclass(frozen=True)
class Figure:
    name: str
    value: float
    unit: str
    higher_is_better: bool
    baseline: str
    baseline_value: float
    ratio: float
    python: str
    date: str
    notes: str = ""
    bar: float | None = None  # the value the project commits to (an upper bound when lower is better)


BENCHMARKS: dict[str, Callable[[], list[Figure]]] = {}


def benchmark(function: Callable[[], list[Figure]]) -> Callable[[], list[Figure]]:
    """Register a function that measures one or more figures."""
    BENCHMARKS[function.__name__] = function
    return function


def figure(
    name: str,
    value: float,
    unit: str,
    *,
    higher_is_better: bool,
    baseline: str,
    baseline_value: float,
    notes: str = "",
    bar: float | None = None,
) -> Figure:
    if higher_is_better:
        ratio = value / baseline_value
    else:  # a figure at zero (no start in collision) is infinitely better than any baseline above it
        ratio = baseline_value / value if value else float("inf")
    return Figure(
        name,
        float(value),
        unit,
        higher_is_better,
        baseline,
        float(baseline_value),
        float(ratio),
        platform.python_version(),
        _dt.date.today().isoformat(),
        notes,
        bar,
    )


def best_of(function: Callable[[], object], repeats: int = 3) -> float:
    """Fastest wall time of ``repeats`` calls: the least disturbed by other load on the machine."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def default_config():
    """``configs/default.yaml``, with its lab data generated (or found current) as
    ``graspflow run`` does: a fresh clone benchmarks without an earlier run."""
    from stages.registry import PIPELINE, load

    repo = Path(__file__).resolve().parents[1]
    path = repo / "configs" / "default.yaml"
    own = {"run_dir": repo / "bench-results" / "run"}  # not runs/default: a reproduce-paper run may hold it
    config = load(path).model_copy(update=own)
    PIPELINE.run(config, ["lab"])
    return config


def default_run(until: str | None = None):
    """The default config with its stages' artifacts current (through ``until``, else all but the report):
    runs/default when a reproduce-paper run left them current, else those stages run (or found current) in
    the benchmark's own run folder."""
    from stages.registry import PIPELINE, load

    repo = Path(__file__).resolve().parents[1]
    config = default_config()
    planned = PIPELINE.upstream_of(until, config) if until else PIPELINE.order(config)
    stages = [name for name in planned if name not in ("lab", "report")]
    reproduced = load(repo / "configs" / "default.yaml", cwd=repo)
    if reproduced.run_dir.is_dir() and all(PIPELINE.status(name, reproduced) is None for name in stages):
        return reproduced
    PIPELINE.run(config, stages)
    return config


def write(figures: list[Figure], out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for fig in figures:
        path = out / f"{fig.name}.json"
        path.write_text(json.dumps(asdict(fig), indent=2) + "\n")
        paths.append(path)
    return paths
