"""Figures: the headless matplotlib backend, and PNGs saved atomically."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..io.atomic import atomic_file  # noqa: E402


def save_figure(figure, path: Path, tight: bool = True) -> Path:
    """Save `figure` as the PNG `path` (replaced whole, never half-written) and close it."""
    path = Path(path)
    if tight:
        figure.tight_layout()
    with atomic_file(path) as partial:
        figure.savefig(partial, format="png")
    plt.close(figure)
    return path
