"""AMRL vector maps (``NAME.vectormap.txt`` / ``.vectormap.json``): a static map as line segments.

PROVISIONAL minimal version (txt read only); the foundation work replaces it keeping the API.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MapFormatError


@dataclass
class VectorMap:
    """Line segments (N, 4) as rows x1, y1, x2, y2 in metres."""

    segments: np.ndarray
    name: str = ""

    def bounds(self) -> tuple[float, float, float, float]:
        s = self.segments
        return (float(min(s[:, 0].min(), s[:, 2].min())), float(min(s[:, 1].min(), s[:, 3].min())),
                float(max(s[:, 0].max(), s[:, 2].max())), float(max(s[:, 1].max(), s[:, 3].max())))


def load_vectormap(path: str | Path) -> VectorMap:
    path = Path(path)
    rows = []
    try:
        text = path.read_text()
    except OSError as e:
        raise MapFormatError(f"cannot read vector map: {e.strerror}", str(path)) from None
    for i, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        parts = [p for p in line.replace(",", " ").split()]
        if len(parts) != 4:
            raise MapFormatError(f"expected 4 columns x1, y1, x2, y2, got {len(parts)}", f"{path}:{i}")
        try:
            rows.append([float(p) for p in parts])
        except ValueError:
            raise MapFormatError(f"non-numeric field in {line.strip()!r}", f"{path}:{i}") from None
    return VectorMap(np.array(rows, dtype=float).reshape(-1, 4), path.name.split(".")[0])
