"""Small-vector arithmetic for the per-step systems, without numpy's per-call overhead.

``np.cross`` spends most of its time on axis handling for the 3-vectors and short stacks of
them that the bag and sensor systems cross every step (~25 µs a call against ~3 µs here). These
helpers do the same multiplications and subtractions in the same order, so they return the same
bits as numpy (``tests/test_vector.py``).
"""

from __future__ import annotations

import numpy as np


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b for 3-vectors or stacks of them along the last axis (broadcast like ``np.cross``)."""
    if a.ndim == 1 and b.ndim == 1:
        (a0, a1, a2), (b0, b1, b2) = a.tolist(), b.tolist()
        return np.array((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0))
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out
