"""The report: how long building it takes on the default run's artifacts, against reading them once."""

from __future__ import annotations

import time

import pyarrow.parquet as pq

from bench.harness import Figure, benchmark, default_run, figure


@benchmark
def report_build() -> list[Figure]:
    from graspflow.report.build import report_pages
    from stages import report as report_stage
    from stages.registry import PIPELINE

    config = default_run()
    folders = PIPELINE.folders(config)
    inputs = [item for item in report_stage.reads(config) if hasattr(item, "table")]
    tables = [folders[item.stage] / f"{item.table}.parquet" for item in inputs]
    tables = [path for path in dict.fromkeys(tables) if path.is_file()]
    figures = [path for folder in folders.values() for path in sorted(folder.glob("*/*.png"))]

    def read_once():
        for path in tables:
            pq.read_table(path)
        for path in figures:
            path.read_bytes()

    begin = time.perf_counter()
    read_once()
    io_seconds = time.perf_counter() - begin
    begin = time.perf_counter()
    report = report_stage.build(PIPELINE.context(config, "report"))
    files = report_pages(report)
    seconds = time.perf_counter() - begin
    return [
        figure(
            "report_build_seconds",
            seconds,
            "s",
            higher_is_better=False,
            baseline="reading the same tables (pyarrow) and figures (bytes) once",
            baseline_value=io_seconds,
            notes=(
                f"{len(report.sections)} sections, {len(tables)} tables, {len(figures)} figures, "
                f"index.html {len(files['index.html']) / 1e6:.1f} MB, on {config.run_dir}"
            ),
            bar=30.0,
        )
    ]
