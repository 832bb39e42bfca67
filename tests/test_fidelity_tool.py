"""tools/fidelity.py's effects within the pairs of a 2³ table, on a response whose effects are
known."""

from __future__ import annotations

import importlib.util
import itertools
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _fidelity_tool():
    spec = importlib.util.spec_from_file_location("fidelity_tool", ROOT / "tools" / "fidelity.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def table() -> pd.DataFrame:
    """A 2³ in the study's actual levels with y = 10 + 3a + 2b − 1.5abc (a, b, c coded ±1)."""
    rows = []
    for a, b, c in itertools.product((-1, 1), repeat=3):
        rows.append({"A": 5.2 + 3.8 * a, "B": 0.32 + 0.18 * b, "C": 0.005 + 0.005 * c,
                     "y": 10 + 3 * a + 2 * b - 1.5 * a * b * c})
    return pd.DataFrame(rows)


def test_pair_effects_of_b_follow_the_three_factor_interaction(table):
    """Within a pair y(b = +1) − y(b = −1) = 4 − 3ac: 1, 7, 7, 1 at (a, c) = (−, −), (+, −),
    (−, +), (+, +); their mean is B's main effect."""
    pairs = _fidelity_tool().pair_effects(table, "y")
    assert pairs == pytest.approx([1.0, 7.0, 7.0, 1.0], abs=1e-12)
    assert sum(pairs) / 4 == pytest.approx(_fidelity_tool().main_effects(table, "y")["B"])
