"""The one-slot memo that keeps a per-step result while its inputs are bit-for-bit the same."""

import numpy as np

from oopdrake.memo import LastValue, bitwise_key


def test_a_kept_value_is_returned_only_for_the_key_it_came_with():
    calls = []

    def compute(value):
        def run():
            calls.append(value)
            return value
        return run

    slot: LastValue[float] = LastValue()
    a = np.array([1.0, 2.0])
    assert slot.get(bitwise_key(a), compute(1.0)) == 1.0
    assert slot.get(bitwise_key(a.copy()), compute(2.0)) == 1.0  # equal bits: kept
    assert slot.get(bitwise_key(np.nextafter(a, 3.0)), compute(3.0)) == 3.0  # one ulp off
    assert slot.get(bitwise_key(a), compute(4.0)) == 4.0  # one slot: the first is gone
    assert calls == [1.0, 3.0, 4.0]


def test_the_key_tells_apart_what_a_value_comparison_would_not():
    """Bits, not values: −0.0 and 0.0 differ (computed again, never wrongly kept); a NaN
    equals itself; an absent input differs from an empty one."""
    assert bitwise_key(np.array([0.0])) != bitwise_key(np.array([-0.0]))
    assert bitwise_key(np.array([np.nan])) == bitwise_key(np.array([np.nan]))
    assert bitwise_key(None) != bitwise_key(np.zeros(0))
    assert bitwise_key(np.arange(3), None) != bitwise_key(np.arange(3), np.zeros(0))
    # A non-contiguous view gives the bytes of its values.
    m = np.arange(12.0).reshape(3, 4)
    assert bitwise_key(m[:, 1]) == bitwise_key(np.array([1.0, 5.0, 9.0]))
