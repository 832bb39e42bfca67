"""SAE J211 CFC filter: coefficients, corridor, zero phase, ends, sampling-rate rule."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import butter

from oopdrake.injury.filters import (
    CFC_CLASSES,
    J211_WD_FACTOR,
    cfc_coefficients,
    cfc_filter,
    pad_samples,
)


def _fit_sine(y: np.ndarray, t: np.ndarray, f: float) -> tuple[float, float]:
    """Least-squares amplitude and phase (rad) of the f-Hz component of y."""
    m = np.column_stack((np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t)))
    (s, c), *_ = np.linalg.lstsq(m, y, rcond=None)
    return float(math.hypot(s, c)), float(math.atan2(c, s))


@pytest.mark.parametrize("cfc", CFC_CLASSES)
@pytest.mark.parametrize("rate_multiple", [10, 20, 100])
def test_coefficients_are_a_prewarped_bilinear_butterworth(cfc: int, rate_multiple: int) -> None:
    fs = rate_multiple * cfc
    b, a = cfc_coefficients(1.0 / fs, cfc)
    b_ref, a_ref = butter(2, J211_WD_FACTOR * cfc, fs=fs)
    np.testing.assert_allclose(b, b_ref, rtol=1e-10)
    np.testing.assert_allclose(a, a_ref, rtol=1e-10, atol=1e-14)
    assert sum(b) / sum(a) == pytest.approx(1.0, rel=1e-12)  # unit DC gain


def test_coefficients_match_j211_formulas_by_hand() -> None:
    dt, cfc = 1e-4, 60
    wd = 2 * math.pi * cfc * 2.0775
    wa = math.sin(wd * dt / 2) / math.cos(wd * dt / 2)
    den = 1 + math.sqrt(2) * wa + wa**2
    b, a = cfc_coefficients(dt, cfc)
    assert b[0] == pytest.approx(wa**2 / den, rel=1e-14)
    assert b[1] == pytest.approx(2 * wa**2 / den, rel=1e-14)
    assert -a[1] == pytest.approx(-2 * (wa**2 - 1) / den, rel=1e-14)
    assert -a[2] == pytest.approx((-1 + math.sqrt(2) * wa - wa**2) / den, rel=1e-14)


@pytest.mark.parametrize("cfc", CFC_CLASSES)
@pytest.mark.parametrize("rate_multiple", [10, 20])
def test_frequency_response_inside_j211_corridor(cfc: int, rate_multiple: int) -> None:
    fs = rate_multiple * cfc
    t = np.arange(int(100 / cfc * fs)) / fs  # 20 periods of the lowest test frequency
    inner = slice(len(t) // 6, -len(t) // 6)
    fh = 5.0 / 3.0 * cfc  # J211 -3 dB frequency of the class

    def gain_db(f: float) -> float:
        y = cfc_filter(np.sin(2 * np.pi * f * t), 1.0 / fs, cfc)
        amp, _ = _fit_sine(y[inner], t[inner], f)
        return 20 * math.log10(amp)

    # Pass band: flat within +0.5/-1 dB up to the class frequency.
    for f in np.linspace(0.2, 1.0, 9) * cfc:
        assert -1.0 <= gain_db(f) <= 0.5, f"{f} Hz"
    # About -3 dB at F_H and falling beyond it.
    assert -4.0 <= gain_db(fh) <= -2.0
    above = [gain_db(f) for f in np.linspace(1.0, 2.4, 8) * fh]
    assert all(np.diff(above) < 0)
    assert gain_db(2 * fh) <= -12.0  # at least the 9 dB/octave roll-off beyond F_H


def test_zero_phase_shift_on_a_sine() -> None:
    fs, cfc, f = 20_000.0, 180, 90.0
    t = np.arange(4000) / fs
    x = np.sin(2 * np.pi * f * t + 0.4)
    y = cfc_filter(x, 1 / fs, cfc)
    inner = slice(500, -500)
    _, phase_x = _fit_sine(x[inner], t[inner], f)
    _, phase_y = _fit_sine(y[inner], t[inner], f)
    assert abs(phase_y - phase_x) < 1e-6
    # the crests are on the same samples
    crest = np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] > x[2:]))[2:-2] + 1
    for i in crest:
        assert y[i] >= y[i - 1] and y[i] >= y[i + 1]


def test_ends_keep_level_and_slope() -> None:
    fs = 10_000.0
    t = np.arange(2000) / fs
    const = np.full_like(t, 3.7)
    np.testing.assert_allclose(cfc_filter(const, 1 / fs, 60), const, rtol=1e-12)
    # A ramp keeps its end values and slope (odd reflection + ramp steady-state start).
    slope = 20.0
    ramp = 5.0 + slope * t
    y = cfc_filter(ramp, 1 / fs, 60)
    np.testing.assert_allclose(y, ramp, rtol=0, atol=1e-9)
    assert (y[1] - y[0]) * fs == pytest.approx(slope, rel=1e-6)
    assert (y[-1] - y[-2]) * fs == pytest.approx(slope, rel=1e-6)


def test_signal_at_rest_at_the_ends_stays_at_rest() -> None:
    # A pulse that starts at rest: the filtered channel starts at rest too (no start-up
    # transient from the padding), and its peak is the filter's, not an end artefact.
    fs = 10_000.0
    t = np.arange(3000) / fs
    x = np.where(t > 0.1, 1.0, 0.0)
    y = cfc_filter(x, 1 / fs, 180)
    assert np.max(np.abs(y[:500])) < 1e-12
    assert np.max(np.abs(y[-500:] - 1.0)) < 1e-12


def test_linear_and_shape_preserving() -> None:
    rng = np.random.default_rng(1)
    x, y = rng.normal(size=500), rng.normal(size=500)
    dt = 1e-4
    np.testing.assert_allclose(
        cfc_filter(2 * x + 3 * y, dt, 600),
        2 * cfc_filter(x, dt, 600) + 3 * cfc_filter(y, dt, 600),
        atol=1e-12,
    )
    assert cfc_filter(x, dt, 600).shape == x.shape


def test_padding_length() -> None:
    assert pad_samples(10_000, 1e-4) == 100  # 10 ms = 100 samples at 10 kHz
    assert pad_samples(10_000, 1e-5) == 1000  # 10 ms at 100 kHz
    assert pad_samples(10_000, 1e-3) == 100  # at least 100 samples
    assert pad_samples(30, 1e-4) == 29  # capped at n - 1


def test_short_signal_is_filtered() -> None:
    y = cfc_filter([1.0, 2.0, 3.0], 1e-4, 60)
    assert y.shape == (3,) and np.all(np.isfinite(y))


@pytest.mark.parametrize(("dt_s", "cfc"), [(1.0 / 9_999.0, 1000), (1.0 / 1_700.0, 180)])
def test_too_low_sampling_rate_is_rejected(dt_s: float, cfc: int) -> None:
    with pytest.raises(ValueError, match="sampling rate .* too low for CFC"):
        cfc_filter(np.zeros(100), dt_s, cfc)


@pytest.mark.parametrize("f_hz", [100.0, 1000.0, 1650.0, 3000.0, 4000.0])
def test_minimum_sampling_rate_is_accepted_and_filters(f_hz: float) -> None:
    """At exactly 10 × CFC (10 kHz for CFC 1000, what a 1e-4 s step gives) the filter runs
    and is still the J211 filter: a tone's gain is the analytic response of a prewarped
    2-pole Butterworth run forward and backward, 1 / (1 + (tan(π·f·T) / wa)⁴) with
    wa = tan(wd·T / 2), wd = 2π·CFC·2.0775 (0.968 at 1 kHz, −0.28 dB: inside J211's ±0.5 dB
    flat band; 0.0038 at 4 kHz), with no phase shift; a constant passes unchanged."""
    dt = 1e-4
    t = np.arange(2000) * dt
    assert np.allclose(cfc_filter(np.full(t.size, 3.0), dt, 1000), 3.0, rtol=0, atol=1e-12)
    y = cfc_filter(np.sin(2 * np.pi * f_hz * t), dt, 1000)
    inner = slice(200, -200)  # away from the padded ends
    amplitude, phase = _fit_sine(y[inner], t[inner], f_hz)
    wa = math.tan(2 * math.pi * 1000 * J211_WD_FACTOR * dt / 2)
    expected = 1.0 / (1.0 + (math.tan(math.pi * f_hz * dt) / wa) ** 4)
    assert amplitude == pytest.approx(expected, rel=1e-6, abs=1e-9)
    assert abs(phase) < 1e-6


@pytest.mark.parametrize("cfc", [0, 100, 1000.5, True, "1000"])
def test_unknown_class_is_rejected(cfc: object) -> None:
    with pytest.raises(ValueError, match="cfc="):
        cfc_filter(np.zeros(100), 1e-5, cfc)  # type: ignore[arg-type]
