"""Run every registered benchmark (or those named with --only) and write their figures."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
from pathlib import Path

import bench
from bench.harness import BENCHMARKS, write


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m bench", description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("bench-results"), help="folder for the JSON figures")
    parser.add_argument("--only", nargs="*", help="names of benchmark functions to run")
    args = parser.parse_args()
    for module in pkgutil.iter_modules(bench.__path__):
        if module.name.startswith("bench_"):
            importlib.import_module(f"bench.{module.name}")
    selected = args.only or list(BENCHMARKS)
    unknown = [name for name in selected if name not in BENCHMARKS]
    if unknown:
        parser.error(f"unknown benchmark(s) {', '.join(unknown)}; known: {', '.join(BENCHMARKS)}")
    for name in selected:
        for fig in BENCHMARKS[name]():
            write([fig], args.out)
            bar = "" if fig.bar is None else f", bar {fig.bar:.4g}"
            base = f"baseline {fig.baseline_value:.4g}, ratio {fig.ratio:.2f}x{bar}"
            print(f"{fig.name}: {fig.value:.4g} {fig.unit} ({base})")


if __name__ == "__main__":
    main()
