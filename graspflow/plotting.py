"""matplotlib's pyplot on the non-interactive Agg backend, imported only when a figure is drawn."""

from __future__ import annotations


def pyplot():
    import matplotlib

    matplotlib.use("Agg")  # stages run headless; figures go to PNG files
    import matplotlib.pyplot as plt

    return plt
