"""Tests of oopdrake.gas.thermo against independent reference values.

Reference values: NIST-JANAF Thermochemical Tables, 4th ed. (M. W. Chase, J. Phys. Chem. Ref.
Data Monograph 9, 1998), https://janaf.nist.gov/ — tables N-023 (N2), O-029 (O2), C-095 (CO2),
H-064 (H2O, ideal gas), Ar-001 (Ar), He-001 (He): columns Cp° [J/(mol K)] and H − H(298.15 K)
[kJ/mol].  (Transcribed from the tables as distributed in the `janaf` 1.4.0 Python package.)
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from oopdrake.errors import UserError
from oopdrake.gas import thermo
from oopdrake.gas.thermo import AIR, INFLATOR_GAS, R_UNIVERSAL, SPECIES, Mixture

# (T [K], Cp° [J/(mol K)], H − H298 [kJ/mol]) from the NIST-JANAF tables named above.
JANAF: dict[str, list[tuple[float, float, float]]] = {
    "N2": [(300, 29.125, 0.054), (500, 29.580, 5.911), (700, 30.754, 11.937),
           (1000, 32.697, 21.463), (2000, 35.971, 56.137), (3000, 37.030, 92.715),
           (6000, 38.276, 205.848)],
    "O2": [(300, 29.385, 0.054), (500, 31.091, 6.084), (700, 32.981, 12.499),
           (1000, 34.870, 22.703), (2000, 37.741, 59.175), (3000, 39.864, 98.013),
           (6000, 44.387, 224.210)],
    "CO2": [(300, 37.221, 0.069), (500, 44.627, 8.305), (1000, 54.308, 33.397),
            (1200, 56.342, 44.473), (2000, 60.350, 91.439), (3000, 62.229, 152.852),
            (6000, 64.957, 343.779)],
    "H2O": [(300, 33.596, 0.062), (400, 34.262, 3.452), (500, 35.226, 6.925),
            (1000, 41.268, 26.000), (1700, 48.935, 57.758), (2000, 51.180, 72.790),
            (3000, 55.748, 126.549), (6000, 60.571, 302.295)],
    "Ar": [(300, 20.786, 0.038), (500, 20.786, 4.196), (1000, 20.786, 14.589),
           (2000, 20.786, 35.375), (6000, 20.786, 118.519)],
    "He": [(300, 20.786, 0.038), (500, 20.786, 4.196), (1000, 20.786, 14.589),
           (2000, 20.786, 35.375), (6000, 20.786, 118.519)],
}
# JANAF H-064 (H2O ideal gas) at and below 500 K: the range we fit ourselves.
JANAF_H2O_LOW = [(200.0, 33.349, -3.282), (298.15, 33.590, 0.0), (300.0, 33.596, 0.062),
                 (400.0, 34.262, 3.452), (500.0, 35.226, 6.925)]

CASES = [(name, T, cp, h) for name, rows in JANAF.items() for (T, cp, h) in rows]


@pytest.mark.parametrize(("name", "T", "cp_ref", "h_ref_kj"), CASES)
def test_species_cp_and_enthalpy_match_janaf(name, T, cp_ref, h_ref_kj):
    sp = SPECIES[name]
    cp = sp.cp_molar(float(T))
    h = sp.h_molar(float(T))
    assert abs(cp - cp_ref) <= 0.002 * cp_ref  # 0.2 %
    h_ref = h_ref_kj * 1e3
    assert abs(h - h_ref) <= 2.0 + 0.002 * abs(h_ref)  # 0.2 % (+2 J/mol near 298 K)


def test_species_enthalpy_is_zero_at_298_15():
    for sp in SPECIES.values():
        assert sp.h_molar(298.15) == pytest.approx(0.0, abs=1e-9)


def test_h2o_below_500k_fit_deviation_from_janaf():
    sp = SPECIES["H2O"]
    dev = [abs(sp.cp_molar(T) - cp) for T, cp, _ in JANAF_H2O_LOW]
    dh = [abs(sp.h_molar(T) - h * 1e3) for T, _, h in JANAF_H2O_LOW]
    print(f"H2O 200-500 K fit: max |cp - JANAF| = {max(dev):.4f} J/(mol K) "
          f"({max(d / c[1] for d, c in zip(dev, JANAF_H2O_LOW, strict=True)) * 100:.3f} %), "
          f"max |H - JANAF| = {max(dh):.2f} J/mol")
    assert max(dev) < 0.01  # J/(mol K); measured 0.0076 (at 500 K)
    assert max(dh) < 2.0  # J/mol
    # Extrapolation below the fit (JANAF 100 K: 33.299) stays sensible.
    assert sp.cp_molar(100.0) == pytest.approx(33.299, rel=0.005)


def test_h2o_fit_joins_nist_range_smoothly_at_500k():
    sp = SPECIES["H2O"]
    eps = 1e-6
    assert abs(sp.cp_molar(500.0 - eps) - sp.cp_molar(500.0 + eps)) < 1e-6
    slope_lo = (sp.cp_molar(500.0 - eps) - sp.cp_molar(500.0 - 1e-3)) / (1e-3 - eps)
    slope_hi = (sp.cp_molar(500.0 + 1e-3) - sp.cp_molar(500.0 + eps)) / (1e-3 - eps)
    assert slope_lo == pytest.approx(slope_hi, rel=1e-3)
    assert sp.h_molar(500.0 - eps) == pytest.approx(sp.h_molar(500.0 + eps), abs=1e-3)


@pytest.mark.parametrize("name", list(SPECIES))
def test_species_continuity_at_range_boundaries(name):
    sp = SPECIES[name]
    eps = 1e-7
    for T in sp._bp:  # all interval boundaries, including the extension points
        assert abs(sp.h_molar(T - eps) - sp.h_molar(T + eps)) < 1e-4  # J/mol
        # cp: published NIST jumps are tiny; documented in Species.cp_jumps
        assert abs(sp.cp_molar(T - eps) - sp.cp_molar(T + eps)) < 0.04  # J/(mol K)
    for _, jump in sp.cp_jumps:
        assert abs(jump) < 0.04
    for shift in sp.h_shifts_j_per_mol:
        assert abs(shift) < 10.0  # J/mol: continuity shifts are small


def test_extrapolation_never_nan_and_bounded():
    T = np.logspace(-2, 5, 400)
    for sp in SPECIES.values():
        cp = sp.cp_molar(T)
        h = sp.h_molar(T)
        assert np.all(np.isfinite(cp)) and np.all(np.isfinite(h))
        assert np.all(cp >= 2.5 * R_UNIVERSAL - 1e-3)
        assert np.all(np.diff(h) > 0.0)
        # above 6000 K cp is held constant at the boundary value
        assert sp.cp_molar(9000.0) == pytest.approx(sp.cp_molar(6000.0 - 1e-9), rel=1e-9)
    for mix in (AIR, INFLATOR_GAS):
        for f in (mix.cp, mix.cv, mix.gamma, mix.h, mix.u):
            assert np.all(np.isfinite(f(T)))
    # CO2 below its 298 K range: linear continuation vs JANAF at 200 K (32.359)
    assert SPECIES["CO2"].cp_molar(200.0) == pytest.approx(32.359, rel=0.02)


def test_mixture_dh_dt_equals_cp_and_u_consistent():
    T = np.linspace(150.0, 7000.0, 997)  # avoids landing exactly on a breakpoint
    d = 1e-3
    for mix in (AIR, INFLATOR_GAS):
        fd_h = (mix.h(T + d) - mix.h(T - d)) / (2 * d)
        np.testing.assert_allclose(fd_h, mix.cp(T), rtol=1e-6)
        fd_u = (mix.u(T + d) - mix.u(T - d)) / (2 * d)
        np.testing.assert_allclose(fd_u, mix.cv(T), rtol=1e-6)
        np.testing.assert_allclose(mix.u(T), mix.h(T) - mix.R * T, rtol=0, atol=1e-6)
        np.testing.assert_allclose(mix.cv(T), mix.cp(T) - mix.R, rtol=1e-12)
        np.testing.assert_allclose(mix.gamma(T), mix.cp(T) / mix.cv(T), rtol=1e-12)
        assert mix.h(298.15) == pytest.approx(0.0, abs=1e-9)


def test_mixture_is_mole_weighted_per_kg():
    T = np.array([250.0, 300.0, 728.0, 1500.0, 2500.0])
    x = INFLATOR_GAS.mole_fractions
    cp_mol = sum(xi * SPECIES[s].cp_molar(T) for s, xi in x.items())
    h_mol = sum(xi * SPECIES[s].h_molar(T) for s, xi in x.items())
    np.testing.assert_allclose(INFLATOR_GAS.cp(T), cp_mol / INFLATOR_GAS.molar_mass, rtol=1e-12)
    np.testing.assert_allclose(INFLATOR_GAS.h(T), h_mol / INFLATOR_GAS.molar_mass, rtol=1e-10,
                               atol=1e-8)


def test_mixture_continuity_at_breakpoints():
    for mix in (AIR, INFLATOR_GAS):
        for T in mix._bp:
            assert abs(mix.h(T - 1e-7) - mix.h(T + 1e-7)) < 1e-2  # J/kg
            assert abs(mix.u(T - 1e-7) - mix.u(T + 1e-7)) < 1e-2


def test_air_gas_constant_and_gamma():
    # Standard dry air: R = 287.05 J/(kg K) (M = 28.9647 g/mol incl. 0.04 % CO2); our 3-species
    # renormalised air gives 287.10 (documented).
    assert AIR.R == pytest.approx(287.05, rel=3e-4)
    assert AIR.gamma(300.0) == pytest.approx(1.400, abs=1e-3)
    assert sum(AIR.mole_fractions.values()) == pytest.approx(1.0, abs=1e-15)
    assert AIR.mole_fractions["N2"] == pytest.approx(0.7808 / 0.9996, rel=1e-12)


def test_inflator_gas_molar_mass_and_sound_speed():
    # 0.4·28.0134 + 0.3·44.0095 + 0.3·18.0153 g/mol (NIST WebBook molecular weights)
    assert INFLATOR_GAS.molar_mass == pytest.approx(29.81280e-3, rel=1e-9)
    assert INFLATOR_GAS.R == pytest.approx(8.314462618 / 29.81280e-3, rel=1e-12)
    # docs/study.md §2: a jet of 508.8 m/s at 728 K; a sonic jet of this gas at 728 K:
    c = math.sqrt(INFLATOR_GAS.gamma(728.0) * INFLATOR_GAS.R * 728.0)
    assert c == pytest.approx(508.8, rel=5e-3)


def test_mass_fraction_constructor_roundtrip():
    m = Mixture.from_mass_fractions(AIR.mass_fractions)
    for s, x in AIR.mole_fractions.items():
        assert m.mole_fractions[s] == pytest.approx(x, rel=1e-12)
    assert m.R == pytest.approx(AIR.R, rel=1e-12)
    assert sum(INFLATOR_GAS.mass_fractions.values()) == pytest.approx(1.0, abs=1e-15)


def test_scalar_and_array_paths_agree_and_types():
    T = np.array([120.0, 298.15, 500.0, 728.0, 1700.0, 5999.0, 8000.0])
    for mix in (AIR, INFLATOR_GAS):
        for f in (mix.cp, mix.cv, mix.gamma, mix.h, mix.u):
            arr = f(T)
            assert isinstance(arr, np.ndarray) and arr.shape == T.shape
            for Ti, ai in zip(T, arr, strict=True):
                v = f(float(Ti))
                assert type(v) is float
                assert v == pytest.approx(ai, rel=1e-13, abs=1e-9)
        cp, cv, h, u = mix.state(728.0)
        assert (cp, cv, h, u) == pytest.approx((mix.cp(728.0), mix.cv(728.0), mix.h(728.0),
                                                mix.u(728.0)), rel=1e-14)
    assert type(AIR.cp(300)) is float  # int input
    assert type(AIR.cp(np.float32(300.0))) is float  # 0-d input returns float


def test_temperature_inversions():
    for mix in (AIR, INFLATOR_GAS):
        for T in (150.0, 293.15, 728.0, 2222.0, 7000.0):
            assert mix.temperature_from_u(mix.u(T)) == pytest.approx(T, rel=1e-12)
            assert mix.temperature_from_h(mix.h(T), T_guess=3000.0) == pytest.approx(T, rel=1e-12)
    with pytest.raises(UserError):
        AIR.temperature_from_u(-1e9)


@pytest.mark.parametrize(
    ("fractions", "match"),
    [
        ({"N2": 1.2, "O2": -0.2}, "negative"),
        ({"N2": 0.5, "O2": 0.4}, "sum to 1"),
        ({"N2": 0.5, "Xe": 0.5}, "known species: N2, O2, CO2, H2O, Ar, He"),
        ({}, "non-empty"),
        ({"N2": float("nan")}, "not finite"),
    ],
)
def test_bad_compositions_raise_user_error(fractions, match):
    with pytest.raises(UserError, match=match):
        Mixture.from_mole_fractions(fractions)
    with pytest.raises(ValueError):  # UserError is a ValueError
        Mixture.from_mass_fractions(fractions)


def test_sum_tolerance_is_1e_6():
    Mixture.from_mole_fractions({"N2": 0.5, "O2": 0.5 + 9e-7})
    with pytest.raises(UserError):
        Mixture.from_mole_fractions({"N2": 0.5, "O2": 0.5 + 2e-6})


def test_unknown_species_lookup():
    with pytest.raises(UserError, match="known species"):
        thermo.species("CH4")
    assert thermo.species("Ar") is SPECIES["Ar"]


@pytest.mark.parametrize("bad", [0.0, -5.0, float("nan"), float("inf"), -1])
def test_bad_temperatures_raise_user_error(bad):
    for f in (INFLATOR_GAS.cp, INFLATOR_GAS.cv, INFLATOR_GAS.gamma, INFLATOR_GAS.h,
              INFLATOR_GAS.u, SPECIES["N2"].cp_molar, SPECIES["N2"].h_molar):
        with pytest.raises(UserError, match="temperature"):
            f(bad)
        with pytest.raises(UserError, match="temperature"):
            f(np.array([300.0, bad]))
    with pytest.raises(UserError):
        INFLATOR_GAS.state(bad)
