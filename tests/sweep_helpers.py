"""A cheap sweep task and its row type, for the tests of the sweep engine and its store."""
from __future__ import annotations

import numpy as np

ROW = np.dtype([("index", "<i8"), ("x", "f8"), ("y", "f8"), ("error", "U40")])


def task(context, index, points):
    """A cheap point: y = x**2 * context; x < 0 fails (its error is the row's)."""
    rows = np.zeros(index.size, dtype=ROW)
    rows["index"], rows["x"] = index, points[:, 0]
    for i, x in enumerate(points[:, 0]):
        if x < 0:
            rows["y"][i], rows["error"][i] = np.nan, f"ValueError: x = {x} < 0"
        else:
            rows["y"][i] = x * x * context
    return rows
