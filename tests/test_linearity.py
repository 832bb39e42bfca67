"""The linearity check's statistics and its place in the report."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("linearity", ROOT / "scenarios" / "linearity.py")
linearity = importlib.util.module_from_spec(spec)
spec.loader.exec_module(linearity)


def test_r_squared_of_a_line_and_of_a_parabola():
    x = np.linspace(0.0, 1.0, 5)
    assert linearity.r_squared(x, 3.0 * x - 1.0) == pytest.approx(1.0)
    # y = x² on 0, .25, .5, .75, 1: r² = 0.625² / (0.625 · 0.6796875) = 0.91954 by hand
    # (sums of squares about the means: Sxy = 0.625, Sxx = 0.625, Syy = 0.6796875).
    y = x**2
    r = np.corrcoef(x, y)[0, 1]
    assert linearity.r_squared(x, y) == pytest.approx(r**2)
    assert linearity.r_squared(x, y) == pytest.approx(0.91954, abs=1e-5)


def test_report_shows_our_r2_beside_the_study(tmp_path):
    from oopdrake.doe.report import _linearity_rows

    header, rows = _linearity_rows(tmp_path)
    assert len(header) == 3 and rows[0][1] == "0.91"
    pd.DataFrame({"factor": ["A", "B", "C"], "r2_peak_vc": [0.5, 0.6, 0.7],
                  "r2_chest_compression": [0.8, 0.9, 0.95]}).to_csv(
        tmp_path / "linearity_r2.csv", index=False)
    header, rows = _linearity_rows(tmp_path)
    assert "R² peak VC (oopdrake)" in header
    assert rows[1][0].startswith("B") and rows[1][2] == "0.6" and rows[1][4] == "0.9"


def test_sweeps_span_the_study_designs_factor_ranges():
    """The sweeps take their fields and ranges from scenarios/paper_doe.yaml (the main job's
    first command runs this before anything else)."""
    from oopdrake.doe.batch import load_batch_design

    design = load_batch_design(ROOT / "scenarios" / "paper_doe.yaml").design
    factors = linearity.study_factors()
    assert list(factors) == [f.key for f in design.factors]
    for f in design.factors:
        assert factors[f.key][:3] == (f.field, f.low, f.high)
