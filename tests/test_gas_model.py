"""The bag gas equations against closed forms and an independent ODE solution."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from oopdrake.errors import UserError
from oopdrake.gas import thermo
from oopdrake.gas.inflator import MassFlowCurve
from oopdrake.gas.model import (
    I_MA,
    I_MG,
    I_T,
    GasModel,
    GasParameters,
    Vent,
    orifice_mass_flow,
)

ARGON = thermo.Mixture.from_mole_fractions({"Ar": 1.0})


def _params(inflow: MassFlowCurve, gas=ARGON, initial=ARGON, eta=0.0, **kw) -> GasParameters:
    return GasParameters(inflow=inflow, inflator_gas=gas, inflator_temperature_k=728.0,
                         initial_gas=initial, fabric_permeability=eta, **kw)


def _integrate(model: GasModel, x: np.ndarray, t_end: float, dt: float, volume, dvdt,
               leak: float = 0.0) -> np.ndarray:
    t = 0.0
    for _ in range(int(round(t_end / dt))):
        x = model.step(t, x, dt, volume(t), dvdt(t), leak)
        t += dt
    return x


def test_closed_tank_constant_inflow_matches_closed_form():
    """Rigid tank, constant argon inflow (constant c_p): m(t) and T(t) in closed form."""
    mdot, volume, t_end = 0.2, 2e-3, 0.02
    model = GasModel(_params(MassFlowCurve([0.0, 1.0], [mdot, mdot])))
    x0 = model.initial_state(volume)
    x = _integrate(model, x0.copy(), t_end, 1e-4, lambda t: volume, lambda t: 0.0)
    cv, cp, r = ARGON.cv(500.0), ARGON.cp(500.0), ARGON.R
    m0, t0 = x0[I_MA], x0[I_T]
    m = m0 + mdot * t_end
    temp = (m0 * cv * t0 + mdot * cp * 728.0 * t_end) / (m * cv)
    assert x[I_MG] + x[I_MA] == pytest.approx(m, rel=1e-12)
    assert x[I_T] == pytest.approx(temp, rel=1e-9)
    assert model.pressure(x, volume) == pytest.approx(m * r * temp / volume, rel=1e-9)
    assert model.energy_balance_error(x0, x) < 1e-12
    assert model.mass_balance_error(x0, x) < 1e-12


def test_adiabatic_compression_keeps_p_v_gamma():
    """Closed bag of argon compressed to a third of its volume: p·V^(5/3) stays constant."""
    model = GasModel(_params(MassFlowCurve([0.0, 1.0], [0.0, 0.0])))
    v0, rate, t_end = 3e-3, -0.2, 0.01  # m³, m³/s, s → V ends at 1e-3 m³
    x0 = model.initial_state(v0)
    x = _integrate(model, x0.copy(), t_end, 1e-5, lambda t: v0 + rate * t, lambda t: rate)
    v1 = v0 + rate * t_end
    gamma = ARGON.gamma(400.0)  # NIST's argon c_p is 20.786 J/(mol·K): γ ≈ 5/3 to 1e-5
    assert gamma == pytest.approx(5.0 / 3.0, rel=1e-4)
    assert ARGON.gamma(300.0) == pytest.approx(ARGON.gamma(900.0), rel=1e-7)
    p0, p1 = model.pressure(x0, v0), model.pressure(x, v1)
    assert p1 * v1**gamma == pytest.approx(p0 * v0**gamma, rel=1e-8)
    assert p1 / p0 > 6.0  # (3)^(5/3) = 6.24: it really was compressed
    assert model.energy_balance_error(x0, x) < 1e-10


@pytest.mark.parametrize("t_end", [0.008, 0.03], ids=["above-ambient", "to-ambient"])
def test_blowdown_through_fabric_matches_independent_solution(t_end):
    """Rigid bag of hot inflator gas leaking through the fabric law vs solve_ivp on (m, U).

    To 30 ms the bag reaches ambient, where √Δp is stiff: the substepping keeps it exact.
    """
    gas = thermo.INFLATOR_GAS
    eta, area, volume = 0.01, 0.1, 3.44e-3
    p_start, t_start = 250e3, 700.0
    params = _params(MassFlowCurve([0.0, 1.0], [0.0, 0.0]), gas=gas, initial=gas, eta=eta,
                     initial_pressure_pa=p_start, initial_temperature_k=t_start)
    model = GasModel(params)
    x0 = model.initial_state(volume)
    x = _integrate(model, x0.copy(), t_end, 5e-5, lambda t: volume, lambda t: 0.0, leak=area)

    p_amb = params.ambient_pressure_pa

    def temperature(m: float, u_total: float) -> float:
        return brentq(lambda temp: gas.u(temp) - u_total / m, 200.0, 3000.0, xtol=1e-12)

    def rhs(_t, y):
        m, u_total = y
        temp = temperature(m, u_total)
        p = m * gas.R * temp / volume
        dp = max(p - p_amb, 0.0)
        mdot = eta * area * math.sqrt(2.0 * (m / volume) * dp)
        return [-mdot, -mdot * gas.h(temp)]  # rigid, adiabatic: dU = −ṁ·h

    m0 = x0[I_MA]
    sol = solve_ivp(rhs, (0.0, t_end), [m0, m0 * gas.u(t_start)], rtol=1e-10, atol=1e-14)
    m_ref, u_ref = sol.y[:, -1]
    t_ref = temperature(m_ref, u_ref)
    assert x[I_MA] == pytest.approx(m_ref, rel=1e-6)
    assert x[I_T] == pytest.approx(t_ref, rel=1e-6)
    assert m_ref < 0.8 * m0  # a real blowdown happened
    assert model.pressure(x, volume) >= p_amb - 1.0


def test_no_fabric_outflow_below_ambient():
    model = GasModel(_params(MassFlowCurve([0.0, 1.0], [0.0, 0.0]), eta=0.01,
                             initial_pressure_pa=90e3))
    x = model.initial_state(1e-3)
    assert model.outflow(x, 1e-3, 0.1) == 0.0


def test_orifice_choked_and_unchoked():
    """Choked flow is linear in p; the unchoked branch meets it continuously at p*."""
    r, g, temp, p_amb = 287.0, 1.4, 300.0, 101_300.0
    p_star = p_amb / (2.0 / (g + 1.0)) ** (g / (g - 1.0))
    below = orifice_mass_flow(1e-4, 1.0, p_star * (1 - 1e-9), temp, r, g, p_amb)
    above = orifice_mass_flow(1e-4, 1.0, p_star * (1 + 1e-9), temp, r, g, p_amb)
    assert below == pytest.approx(above, rel=1e-6)
    choked = orifice_mass_flow(1e-4, 1.0, 4 * p_amb, temp, r, g, p_amb)
    # Textbook choked flow: ṁ = A·p·√(γ/(R·T))·(2/(γ+1))^((γ+1)/(2(γ−1))) = 0.0404·A·p/√T (air).
    assert choked == pytest.approx(0.040418 * 1e-4 * 4 * p_amb / math.sqrt(temp), rel=1e-3)
    assert orifice_mass_flow(1e-4, 1.0, p_amb, temp, r, g, p_amb) == 0.0


@pytest.mark.parametrize("eta", [-0.1, 1.5, math.nan])
def test_bad_permeability_is_a_user_error(eta):
    with pytest.raises(UserError, match="fabric_permeability"):
        _params(MassFlowCurve([0.0, 1.0], [0.0, 0.0]), eta=eta)


def test_bad_vent_is_a_user_error():
    with pytest.raises(UserError, match="discharge_coefficient"):
        Vent(1e-4, 1.5)


def test_one_step_is_classic_rk4_of_the_derivatives_to_the_bit():
    """A step that needs no substep is x + h/6·(k1 + 2k2 + 2k3 + k4) of :meth:`derivatives`
    evaluated on numpy arrays: the step runs on plain floats for speed, and must give the
    same bits (the channels of a run are compared bit for bit across such changes)."""
    air = thermo.Mixture.from_mole_fractions({"N2": 0.79, "O2": 0.21})
    model = GasModel(_params(MassFlowCurve([0.0, 0.01, 0.03], [0.0, 2.0, 0.5]), initial=air,
                             eta=0.01, heat_transfer_coefficient_w_per_m2k=30.0))
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(200):
        x = model.initial_state(2e-3)
        x[I_MG], x[I_T] = rng.uniform(0.0, 3e-3), rng.uniform(300.0, 800.0)
        t, h = rng.uniform(0.0, 0.03), 5e-5
        volume, dvdt, leak = rng.uniform(1e-3, 4e-3), rng.normal() * 0.05, rng.uniform(0, 0.04)
        if model.substeps(t, x, h, volume, dvdt, leak) != 1:
            continue
        f = model.derivatives
        k1 = f(t, x, volume, dvdt, leak, leak)
        vh = max(volume + 0.5 * h * dvdt, 1e-12)
        k2 = f(t + 0.5 * h, x + 0.5 * h * k1, vh, dvdt, leak, leak)
        k3 = f(t + 0.5 * h, x + 0.5 * h * k2, vh, dvdt, leak, leak)
        k4 = f(t + h, x + h * k3, max(volume + h * dvdt, 1e-12), dvdt, leak, leak)
        expected = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        assert model.step(t, x, h, volume, dvdt, leak, leak).tobytes() == expected.tobytes()
        checked += 1
    assert checked > 100
