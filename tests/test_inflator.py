"""Tests of oopdrake.gas.inflator: tabulated mass flow, reference curve, tank-test inversion.

The tank-test tests synthesise a pressure trace from a known ṁ(t) by forward-integrating the
tank model (mass and energy ODEs) with scipy.integrate.solve_ivp, an independent path from the
algebraic energy-integral inversion, and check that the inversion recovers ṁ(t).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import quad, solve_ivp

from oopdrake.bag.layout import STUDY_FULL_VOLUME_M3, BagLayout
from oopdrake.errors import UserError
from oopdrake.gas import inflator as inf
from oopdrake.gas import thermo
from oopdrake.gas.inflator import MassFlowCurve

# ---------------------------------------------------------------------------------------------
# MassFlowCurve
# ---------------------------------------------------------------------------------------------

T_TAB = [0.0, 0.002, 0.005, 0.010, 0.020]
M_TAB = [0.0, 0.10, 0.30, 0.30, 0.05]


def test_piecewise_linear_evaluation():
    c = MassFlowCurve(T_TAB, M_TAB)
    for t, m in zip(T_TAB, M_TAB, strict=True):
        assert c(t) == pytest.approx(m, abs=1e-15)
    assert c(0.001) == pytest.approx(0.05)
    assert c(0.0035) == pytest.approx(0.20)
    assert c(0.015) == pytest.approx(0.175)
    assert c(-1e-3) == 0.0 and c(0.020001) == 0.0 and c(math.inf) == 0.0 and c(-math.inf) == 0.0
    ts = np.linspace(-0.005, 0.025, 301)
    arr = c(ts)
    assert isinstance(arr, np.ndarray)
    np.testing.assert_allclose(arr, [c(float(x)) for x in ts], rtol=1e-14, atol=1e-16)
    assert type(c(0.003)) is float
    assert c.peak_kg_per_s == 0.30 and c.t_start_s == 0.0 and c.t_end_s == 0.020


def test_exact_mass_integral():
    c = MassFlowCurve(T_TAB, M_TAB)
    # trapezoids by hand: 0.0001 + 0.0006 + 0.0015 + 0.00175
    assert c.total_mass() == pytest.approx(0.00395, rel=1e-13)
    assert c.mass_between(-1.0, 1.0) == pytest.approx(0.00395, rel=1e-13)
    # partial intervals, against adaptive quadrature with the kinks as break points
    for a, b in [(0.001, 0.0035), (0.0035, 0.017), (-0.01, 0.003), (0.012, 0.5), (0.004, 0.004)]:
        ref = quad(c, a, b, points=[x for x in T_TAB if a < x < b] or None, epsabs=1e-15)[0]
        assert c.mass_between(a, b) == pytest.approx(ref, rel=1e-10, abs=1e-16)
    assert c.mass_between(0.017, 0.0035) == pytest.approx(-c.mass_between(0.0035, 0.017))
    np.testing.assert_allclose(c.cumulative_mass(np.array(T_TAB)),
                               [0.0, 0.0001, 0.0007, 0.0022, 0.00395], rtol=1e-12, atol=1e-18)


def test_scaled():
    c = MassFlowCurve(T_TAB, M_TAB)
    s = c.scaled(5.2)
    assert s(0.0035) == pytest.approx(5.2 * c(0.0035))
    assert s.total_mass() == pytest.approx(5.2 * c.total_mass())
    assert c(0.0035) == pytest.approx(0.20)  # original unchanged
    for bad in (0.0, -1.0, float("nan"), float("inf"), "x"):
        with pytest.raises(UserError, match="factor"):
            c.scaled(bad)


@pytest.mark.parametrize(
    ("times", "mdot", "match"),
    [
        ([0.0, 0.002, 0.001], [0.0, 1.0, 0.0], "strictly increasing"),
        ([0.0, 0.001, 0.001], [0.0, 1.0, 0.0], "strictly increasing"),
        ([0.0, 0.001, 0.002], [0.0, -0.1, 0.0], "negative"),
        ([0.0, float("nan")], [0.0, 1.0], "finite"),
        ([0.0, 0.001], [0.0, float("inf")], "finite"),
        ([0.0, 0.001, 0.002], [0.0, 1.0], "points"),
        ([0.0], [1.0], "at least 2"),
        ([[0.0, 1.0]], [[0.0, 1.0]], "1-D"),
        (["a", "b"], [0.0, 1.0], "numbers"),
    ],
)
def test_bad_curves_raise_user_error(times, mdot, match):
    with pytest.raises(UserError, match=match):
        MassFlowCurve(times, mdot)


def test_nan_time_raises():
    c = MassFlowCurve(T_TAB, M_TAB)
    with pytest.raises(UserError):
        c(float("nan"))
    with pytest.raises(UserError):
        c(np.array([0.0, float("nan")]))
    with pytest.raises(UserError):
        c.mass_between(0.0, float("nan"))


def test_table_is_read_only():
    c = MassFlowCurve(T_TAB, M_TAB)
    with pytest.raises(ValueError):
        c.mdot_kg_per_s[1] = 5.0


# ---------------------------------------------------------------------------------------------
# Reference curve
# ---------------------------------------------------------------------------------------------


def test_reference_curve_shape():
    peak, rise, hold, decay = 0.06, 0.003, 0.010, 0.025
    c = inf.reference_curve_shape(peak, rise, hold, decay, 201)
    assert len(c.times_s) == 201
    assert c(0.0) == 0.0 and c(rise) == pytest.approx(peak)
    assert c(rise / 2) == pytest.approx(peak / 2)
    assert c(rise + hold / 2) == pytest.approx(peak)
    assert c(rise + hold + decay / 2) == pytest.approx(peak / 2, rel=1e-3)
    assert c.t_end_s == pytest.approx(rise + hold + decay) and c(c.t_end_s) == 0.0
    exact = peak * (rise / 2 + hold + decay / 2)
    assert c.total_mass() == pytest.approx(exact, rel=1e-4)  # O(n^-2) table error in the decay
    assert np.all(np.diff(c.mdot_kg_per_s[3:]) <= 0.0)  # monotone decay
    c0 = inf.reference_curve_shape(peak, rise, 0.0, decay, 11)  # no plateau
    assert c0.peak_kg_per_s == pytest.approx(peak) and len(c0.times_s) == 11


def test_reference_curve_shape_progressive_rise():
    """ṁ = peak·(t/rise)^2 on the rise delivers a third of the ramp-shaped peak·rise."""
    peak, rise, decay = 0.06, 0.020, 0.008
    c = inf.reference_curve_shape(peak, rise, 0.0, decay, 201, rise_exponent=2.0)
    assert len(c.times_s) == 201
    assert c(rise / 2) == pytest.approx(peak / 4, rel=1e-3)
    assert c(rise) == pytest.approx(peak) and c.peak_kg_per_s == pytest.approx(peak)
    m = c.mdot_kg_per_s
    k = int(np.argmax(m))
    assert np.all(np.diff(m[: k + 1]) > 0.0) and np.all(np.diff(m[k:]) <= 0.0)
    exact = peak * (rise / 3 + decay / 2)
    assert c.total_mass() == pytest.approx(exact, rel=1e-3)  # O(n^-2) in the curved parts
    ramp = inf.reference_curve_shape(peak, rise, 0.0, decay, 201, rise_exponent=1.0)
    assert ramp.total_mass() - c.total_mass() == pytest.approx(peak * rise / 6, rel=1e-3)


def test_reference_curve_nominal_inflator():
    ref = inf.reference_curve()
    assert ref.peak_kg_per_s == pytest.approx(inf.REFERENCE_PEAK_KG_PER_S)
    assert len(ref.times_s) == inf.REFERENCE_N_POINTS
    rise, hold, decay = inf.REFERENCE_RISE_S, inf.REFERENCE_HOLD_S, inf.REFERENCE_DECAY_S
    n = inf.REFERENCE_RISE_EXPONENT
    assert ref.t_end_s == pytest.approx(rise + hold + decay) == pytest.approx(inf.REFERENCE_BURN_S)
    exact = inf.REFERENCE_PEAK_KG_PER_S * (rise / (n + 1) + hold + decay / 2)
    assert ref.total_mass() == pytest.approx(exact, rel=2e-3)  # 41-point table of the shape
    nominal = ref.scaled(inf.NOMINAL_FACTOR_A)
    # Independent of the calibrated constants: at its 168 kPa peak the full 3.44 L bag holds at
    # least p·V/(R·T) of gas with T at most γ·T_in (a rigid vessel filled from a 728 K jet),
    # less the folded bag's air; the rest of the gas has leaked through the fabric.
    gas = inf.INFLATOR_GAS
    t_max = float(gas.gamma(inf.INFLATOR_TEMPERATURE_K)) * inf.INFLATOR_TEMPERATURE_K
    folded = BagLayout()
    air_kg = (101_325.0 * folded.footprint_area_m2 * folded.initial_depth_m
              / (thermo.AIR.R * 293.15))
    held_kg = 168e3 * STUDY_FULL_VOLUME_M3 / (gas.R * t_max) - air_kg
    assert held_kg > 2e-3
    assert held_kg <= nominal.total_mass() <= 10e-3


@pytest.mark.parametrize(
    "args",
    [
        (0.0, 0.003, 0.01, 0.025, 41),
        (0.06, 0.0, 0.01, 0.025, 41),
        (0.06, 0.003, -0.01, 0.025, 41),
        (0.06, 0.003, 0.01, 0.0, 41),
        (0.06, 0.003, 0.01, 0.025, 4),
        (0.06, 0.003, 0.01, 0.025, 40.5),
        (float("nan"), 0.003, 0.01, 0.025, 41),
        (0.06, 0.003, 0.01, 0.025, 41, 0.5),
        (0.06, 0.003, 0.01, 0.025, 41, float("inf")),
    ],
)
def test_reference_curve_shape_bad_inputs(args):
    with pytest.raises(UserError):
        inf.reference_curve_shape(*args)


def _sound_speed_mps(temperature_k: float) -> float:
    gas = inf.INFLATOR_GAS
    cp = gas.cp(temperature_k)
    return math.sqrt(cp / (cp - gas.R) * gas.R * temperature_k)


def test_inflator_temperature_reading_makes_the_studys_sonic_jet():
    """docs/study.md §2 prints 7280 K; we read 728 K because the study's jet (508.8 m/s) leaves a
    choked inflator at the speed of sound: a = sqrt(k·R·T) of the inflator gas at our
    temperature is within 1 % of it (508.4 m/s), at the printed one three times it."""
    assert _sound_speed_mps(inf.INFLATOR_TEMPERATURE_K) == pytest.approx(
        inf.INFLATOR_JET_VELOCITY_M_PER_S, rel=0.01)
    assert _sound_speed_mps(10.0 * inf.INFLATOR_TEMPERATURE_K) > 2.5 * (
        inf.INFLATOR_JET_VELOCITY_M_PER_S)


# ---------------------------------------------------------------------------------------------
# Tank-test inversion
# ---------------------------------------------------------------------------------------------

V_TANK = 0.0283  # m³: the common 1 ft³ (28.3 L) inflator test tank
P0, T0 = 101325.0, 293.15
PEAK, TAU = 0.3, 0.03  # known ṁ(t) = PEAK sin²(π t / TAU) on [0, TAU]: 4.5 g
T_S = np.linspace(0.0, 0.06, 3001)  # 20 µs sampling


def known_mdot(t: float) -> float:
    return PEAK * math.sin(math.pi * t / TAU) ** 2 if 0.0 <= t <= TAU else 0.0


def known_mass(t: np.ndarray) -> np.ndarray:
    """Exact ∫_0^t ṁ dt of known_mdot, kg."""
    tc = np.clip(t, 0.0, TAU)
    return PEAK * (tc / 2 - TAU / (4 * math.pi) * np.sin(2 * math.pi * tc / TAU))


KNOWN = np.array([known_mdot(x) for x in T_S])
M_TOTAL = PEAK * TAU / 2


def forward_adiabatic(gas, initial_gas, t_in):
    """Tank pressure, gas mass and temperature by integrating the mass and energy ODEs."""
    m_a = P0 * V_TANK / (initial_gas.R * T0)
    h_in = gas.h(t_in)

    def rhs(t, y):
        m_g, temp = y
        md = known_mdot(t)
        heat_cap = m_a * initial_gas.cv(temp) + m_g * gas.cv(temp)
        return [md, md * (h_in - gas.u(temp)) / heat_cap]  # (m cv) dT/dt = ṁ (h_in − u_g)

    sol = solve_ivp(rhs, (0.0, T_S[-1]), [0.0, T0], t_eval=T_S, method="DOP853", rtol=1e-11,
                    atol=[1e-14, 1e-9], max_step=2e-4)
    assert sol.success
    m_g, temp = sol.y
    p = (m_a * initial_gas.R + m_g * gas.R) * temp / V_TANK
    return p, m_g, temp


@pytest.fixture(scope="module")
def inflator_into_air():
    return forward_adiabatic(thermo.INFLATOR_GAS, thermo.AIR, inf.INFLATOR_TEMPERATURE_K)


def test_constant_property_inversion_recovers_known_flow():
    # Argon into argon: cp constant, so dp/dt = γ R T_in ṁ / V exactly.
    ar = thermo.Mixture.from_mole_fractions({"Ar": 1.0})
    t_in = 728.0
    gam, r = ar.gamma(t_in), ar.R
    sol = solve_ivp(lambda t, y: [gam * r * t_in * known_mdot(t) / V_TANK], (0.0, T_S[-1]), [P0],
                    t_eval=T_S, method="DOP853", rtol=1e-12, atol=1e-6, max_step=2e-4)
    p = sol.y[0]
    c = inf.mass_flow_constant_properties(T_S, p, V_TANK, ar, t_in)
    assert np.max(np.abs(c(T_S) - KNOWN)) < 1e-5 * PEAK  # measured 1.8e-6
    assert c.total_mass() == pytest.approx(M_TOTAL, rel=1e-6)
    # the general energy-integral inversion reduces to the same thing for a perfect gas
    g = inf.invert_tank_test(T_S, p, V_TANK, ar, t_in, P0, T0, initial_gas=ar)
    assert np.max(np.abs(g.mdot_raw_kg_per_s - KNOWN)) < 1e-5 * PEAK


def test_general_inversion_recovers_known_flow(inflator_into_air):
    p, m_g, temp = inflator_into_air
    res = inf.invert_tank_test(T_S, p, V_TANK, thermo.INFLATOR_GAS, inf.INFLATOR_TEMPERATURE_K,
                               P0, T0)
    np.testing.assert_allclose(res.temperature_k, temp, rtol=1e-9)
    np.testing.assert_allclose(res.gas_mass_kg, m_g, rtol=0, atol=1e-10 * M_TOTAL)
    assert np.max(np.abs(res.mdot_raw_kg_per_s - KNOWN)) < 1e-5 * PEAK  # measured 1.9e-6
    assert res.curve.total_mass() == pytest.approx(M_TOTAL, rel=1e-6)
    curve = inf.mass_flow_from_tank_test(T_S, p, V_TANK, thermo.INFLATOR_GAS,
                                         inf.INFLATOR_TEMPERATURE_K, P0, T0)
    np.testing.assert_allclose(curve(T_S), res.curve(T_S))
    # initial_pressure_pa=None takes the first sample (here exactly P0)
    res0 = inf.invert_tank_test(T_S, p, V_TANK, thermo.INFLATOR_GAS, 728.0, None, T0)
    np.testing.assert_allclose(res0.mdot_raw_kg_per_s, res.mdot_raw_kg_per_s, atol=1e-9)


def test_constant_property_formula_is_biased_for_air_filled_tank(inflator_into_air):
    # With the tank initially full of air, V dp/dt / (γ R T_in) over-estimates the mass (the
    # energy also heats the air): ~23 % here.  The general inversion is needed.
    p, _, _ = inflator_into_air
    c = inf.mass_flow_constant_properties(T_S, p, V_TANK, thermo.INFLATOR_GAS, 728.0)
    assert c.total_mass() > 1.1 * M_TOTAL


def test_isothermal_inversion_recovers_known_flow():
    gas, air = thermo.INFLATOR_GAS, thermo.AIR
    m_a = P0 * V_TANK / (air.R * T0)
    m_g = known_mass(T_S)
    p = (m_a * air.R + m_g * gas.R) * T0 / V_TANK
    c = inf.mass_flow_from_tank_test(T_S, p, V_TANK, gas, 728.0, P0, T0, adiabatic=False)
    assert np.max(np.abs(c(T_S) - KNOWN)) < 1e-5 * PEAK


def test_noisy_trace_is_smoothed(inflator_into_air):
    p, _, _ = inflator_into_air
    rng = np.random.default_rng(12345)
    noisy = p + rng.normal(0.0, 50.0, p.size)  # 50 Pa rms sensor noise
    res = inf.invert_tank_test(T_S, noisy, V_TANK, thermo.INFLATOR_GAS, 728.0, P0, T0,
                               smoothing_window=51)
    raw_mass = np.trapezoid(res.mdot_raw_kg_per_s, T_S)
    assert raw_mass == pytest.approx(M_TOTAL, rel=5e-3)
    assert res.curve.peak_kg_per_s == pytest.approx(PEAK, rel=0.1)
    assert np.all(res.curve.mdot_kg_per_s >= 0.0)


def test_non_uniform_sampling():
    t = np.sort(np.concatenate([T_S, [0.012345, 0.023457]]))  # off-grid extra samples
    ar = thermo.Mixture.from_mole_fractions({"Ar": 1.0})
    p = P0 + ar.gamma(728.0) * ar.R * 728.0 / V_TANK * known_mass(t)
    with pytest.raises(UserError, match="uniformly"):
        inf.mass_flow_constant_properties(t, p, V_TANK, ar, 728.0)
    c = inf.mass_flow_constant_properties(t, p, V_TANK, ar, 728.0, smoothing_window=None)
    assert c.total_mass() == pytest.approx(M_TOTAL, rel=1e-5)
    assert np.max(np.abs(c(t) - [known_mdot(x) for x in t])) < 2e-3 * PEAK


def test_tank_test_bad_inputs(inflator_into_air):
    p, _, _ = inflator_into_air
    g = thermo.INFLATOR_GAS
    with pytest.raises(UserError, match="absolute"):
        inf.mass_flow_from_tank_test(T_S, p - P0 + 1.0, V_TANK, g, 728.0)  # gauge pressure
    with pytest.raises(UserError, match="absolute"):
        inf.mass_flow_from_tank_test(T_S, p - P0, V_TANK, g, 728.0)  # p[0] = 0
    with pytest.raises(UserError, match="samples"):
        inf.mass_flow_from_tank_test(T_S[:-1], p, V_TANK, g, 728.0)
    with pytest.raises(UserError, match="strictly increasing"):
        inf.mass_flow_from_tank_test(T_S[::-1], p, V_TANK, g, 728.0)
    with pytest.raises(UserError, match="tank_volume"):
        inf.mass_flow_from_tank_test(T_S, p, -1.0, g, 728.0)
    with pytest.raises(UserError, match="smoothing_window"):
        inf.mass_flow_from_tank_test(T_S, p, V_TANK, g, 728.0, smoothing_window=10)
    with pytest.raises(UserError):
        inf.mass_flow_from_tank_test(T_S, p, V_TANK, g, 0.0)
    with pytest.raises(UserError):
        inf.mass_flow_constant_properties(T_S, p, V_TANK, g, 728.0, gamma=0.9)


def _tank_tool():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "tools" / "tank_test.py"
    spec = importlib.util.spec_from_file_location("tank_test", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_tank_test_tool_turns_a_trace_into_the_known_flow(inflator_into_air, tmp_path, capsys):
    """tools/tank_test.py on the tank trace of a known 4.5 g sin² inflator (the forward model
    above) writes its mass flow and places it on factor A by gas mass."""
    p, _, _ = inflator_into_air
    trace = tmp_path / "tank.csv"
    pd.DataFrame({"time_s": T_S, "pressure_pa": p}).to_csv(trace, index=False)
    assert _tank_tool().main([str(trace), "--tank-volume-m3", str(V_TANK)]) == 0
    curve = pd.read_csv(tmp_path / "tank_mdot.csv")
    np.testing.assert_allclose(curve["mdot_kg_per_s"], KNOWN, rtol=0, atol=1e-5 * PEAK)
    a = M_TOTAL / inf.reference_curve().total_mass()
    assert f"factor A with the same gas mass: {a:.3g}" in capsys.readouterr().out


def test_tank_test_tool_bad_trace_is_one_line_and_writes_nothing(tmp_path, capsys):
    trace = tmp_path / "gauge.csv"
    pd.DataFrame({"time_s": [0.0, 0.001], "p_kpa": [0.0, 50.0]}).to_csv(trace, index=False)
    assert _tank_tool().main([str(trace)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "pressure_pa" in err and "gauge.csv" in err
    assert not (tmp_path / "gauge_mdot.csv").exists()
