"""Benchmarks: ``python -m bench --out bench-results`` writes one JSON file per figure."""
