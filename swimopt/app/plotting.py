"""Plotting defaults of the app layer: the one place that picks a matplotlib backend.

Library modules only build figures (``.plot(ax=None)`` returns the figure); the app writes
them to files, so it selects the non-interactive Agg backend before pyplot is imported
and never opens a window.
"""

from __future__ import annotations

import io
from pathlib import Path
from types import ModuleType

from .io import write_bytes

__all__ = ["DPI", "pyplot", "save_figure"]

#: resolution of the PNG figures the runners and reports write
DPI = 120


def pyplot() -> ModuleType:
    """matplotlib.pyplot on the Agg backend (the app writes files, never shows windows)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path, *, dpi: int = DPI, tight: bool = True) -> Path:
    """Write a figure as PNG (``bbox_inches="tight"`` unless ``tight=False``), atomically,
    and release it."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, **({"bbox_inches": "tight"} if tight else {}))
    pyplot().close(fig)
    return write_bytes(path, buf.getvalue())
