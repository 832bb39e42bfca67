"""Keeping a per-step result while its inputs are bit-for-bit the same.

With Drake's sampled output ports the plant steps in an unrestricted update before the other
systems' discrete updates, so the loggers at a step's end and the updates at the next step's
start ask a system for the same values under different cache tickets: Drake's cache cannot
tell they are equal, and the system computes them twice. A system whose result costs more
than reading its inputs keeps the last result in a :class:`LastValue` with the bytes of the
inputs it came from (:func:`bitwise_key`) and returns it while they are the same.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar

import numpy as np

T = TypeVar("T")


def bitwise_key(*arrays: np.ndarray | None) -> bytes:
    """The bytes of some input values (None: absent), to tell bit-for-bit equal inputs."""
    return b"|".join(b"-" if a is None else np.ascontiguousarray(a).tobytes() for a in arrays)


class LastValue(Generic[T]):
    """One slot: the last value computed and the key of the inputs it came from."""

    __slots__ = ("_key", "_value")

    def __init__(self) -> None:
        self._key: bytes | None = None
        self._value: T | None = None

    def get(self, key: bytes, compute: Callable[[], T]) -> T:
        """The kept value if ``key`` is the kept one, else ``compute()`` (then kept)."""
        if key != self._key:
            self._value = compute()
            self._key = key
        return self._value  # type: ignore[return-value]
