"""Finding the worst sample of a table of values, where a NaN counts as worse than any number."""

from __future__ import annotations

import numpy as np


def worst_index(values: np.ndarray) -> tuple[int, ...]:
    """The index of the largest value (the first NaN if there is one)."""
    values = np.asarray(values, dtype=float)
    flat = int(np.argmax(np.where(np.isnan(values), np.inf, values)))
    return tuple(int(i) for i in np.unravel_index(flat, values.shape))


def exceeds(value: float, limit: float) -> bool:
    """value > limit, and True for a NaN (a value that is not a number holds no limit)."""
    return not value <= limit
