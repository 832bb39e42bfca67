"""Uniform-pressure airbag gas: the control-volume equations, free of Drake.

An open, variable-volume control volume holding two gas components of fixed composition: the
inflator gas and the gas that filled the folded bag (air). Both share one temperature.
State vector (all SI)::

    x = [m_inflator_kg, m_initial_kg, T_k,
         m_in_cum_kg, m_out_cum_kg, h_in_cum_j, h_out_cum_j, work_cum_j, heat_cum_j]

The first three are the physical state; the rest are running integrals of the boundary fluxes,
kept so that mass and energy conservation can be checked after a run (not assumed).

Mass:    dm_g/dt = ṁ_in − Y_g·ṁ_out,     dm_a/dt = −Y_a·ṁ_out
Energy:  dU/dt   = ṁ_in·h_g(T_in) − ṁ_out·h(T) − p·dV/dt − Q̇,   U = m_g·u_g(T) + m_a·u_a(T)
which, expanded with du/dT = c_v, gives the temperature equation used here:
         m·c_v·dT/dt = ṁ_in·(h_g(T_in) − u_g(T)) − ṁ_out·R·T − p·dV/dt − Q̇
(Wang & Nefske 1988; the same balance as OpenRadioss airbag1.F.)

Outflow through the fabric follows the study's law ṁ = η·A_fabric·√(2·ρ·Δp) with Δp = p − p_amb,
zero while Δp ≤ 0. Optional vents use the isentropic orifice law, choked or unchoked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from oopdrake.errors import UserError
from oopdrake.gas.inflator import MassFlowCurve
from oopdrake.gas.thermo import Mixture

#: Ambient pressure of the study (docs/study.md §2), Pa.
AMBIENT_PRESSURE_PA = 101_300.0
#: Ambient temperature, K (assumption: 20 °C laboratory, as in typical tank and bag tests).
AMBIENT_TEMPERATURE_K = 293.15

N_STATE = 9
I_MG, I_MA, I_T, I_MIN, I_MOUT, I_HIN, I_HOUT, I_W, I_Q = range(N_STATE)


@dataclass(frozen=True)
class Vent:
    """A discrete vent hole: area (m²) and discharge coefficient (–)."""

    area_m2: float
    discharge_coefficient: float = 0.65

    def __post_init__(self) -> None:
        if not (self.area_m2 >= 0.0 and math.isfinite(self.area_m2)):
            raise UserError(f"Vent.area_m2 = {self.area_m2} must be finite and ≥ 0")
        if not 0.0 < self.discharge_coefficient <= 1.0:
            raise UserError(
                f"Vent.discharge_coefficient = {self.discharge_coefficient} is outside (0, 1]"
            )


def orifice_mass_flow(
    area_m2: float, cd: float, p_pa: float, t_k: float, r: float, gamma: float, p_amb_pa: float
) -> float:
    """Isentropic orifice mass flow (kg/s) from a reservoir at (p, T) to ambient, choked or not."""
    if p_pa <= p_amb_pa or area_m2 <= 0.0:
        return 0.0
    pr = p_amb_pa / p_pa
    critical = (2.0 / (gamma + 1.0)) ** (gamma / (gamma - 1.0))
    if pr <= critical:  # choked: sonic throat
        psi = math.sqrt(gamma) * (2.0 / (gamma + 1.0)) ** ((gamma + 1.0) / (2.0 * (gamma - 1.0)))
    else:
        psi = math.sqrt(
            2.0 * gamma / (gamma - 1.0) * (pr ** (2.0 / gamma) - pr ** ((gamma + 1.0) / gamma))
        )
    return cd * area_m2 * p_pa * psi / math.sqrt(r * t_k)


@dataclass(frozen=True)
class GasParameters:
    """Everything the gas model needs besides the bag geometry (SI units)."""

    inflow: MassFlowCurve
    inflator_gas: Mixture
    inflator_temperature_k: float
    initial_gas: Mixture
    fabric_permeability: float
    initial_pressure_pa: float = AMBIENT_PRESSURE_PA
    initial_temperature_k: float = AMBIENT_TEMPERATURE_K
    ambient_pressure_pa: float = AMBIENT_PRESSURE_PA
    ambient_temperature_k: float = AMBIENT_TEMPERATURE_K
    vents: tuple[Vent, ...] = field(default_factory=tuple)
    #: Convective heat-transfer coefficient to the fabric, W/(m²·K); 0 = adiabatic (default).
    heat_transfer_coefficient_w_per_m2k: float = 0.0

    def __post_init__(self) -> None:
        eta = self.fabric_permeability
        if not (math.isfinite(eta) and 0.0 <= eta <= 1.0):
            raise UserError(f"GasParameters.fabric_permeability = {eta} is outside [0, 1] (a "
                            "free-area ratio)")
        for name in ("inflator_temperature_k", "initial_pressure_pa", "initial_temperature_k",
                     "ambient_pressure_pa", "ambient_temperature_k"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise UserError(f"GasParameters.{name} = {value} must be finite and > 0")
        if not self.heat_transfer_coefficient_w_per_m2k >= 0.0:
            raise UserError("GasParameters.heat_transfer_coefficient_w_per_m2k must be ≥ 0")


class GasModel:
    """Right-hand side, derived quantities and one-step integration of the bag gas."""

    def __init__(self, params: GasParameters) -> None:
        self.p = params
        self._rg = params.inflator_gas.R
        self._ra = params.initial_gas.R
        self._h_in = params.inflator_gas.h(params.inflator_temperature_k)

    # --- state helpers -------------------------------------------------------------------
    def initial_state(self, volume_m3: float) -> np.ndarray:
        """State of a folded bag of the given volume filled with the initial gas."""
        if not volume_m3 > 0.0:
            raise UserError(f"initial bag volume {volume_m3} m³ must be > 0")
        x = np.zeros(N_STATE)
        x[I_MA] = self.p.initial_pressure_pa * volume_m3 / (self._ra * self.p.initial_temperature_k)
        x[I_T] = self.p.initial_temperature_k
        return x

    def gas_constant(self, x: np.ndarray) -> float:
        """Mixture gas constant R (J/(kg·K)) of the bag content."""
        m = x[I_MG] + x[I_MA]
        return (x[I_MG] * self._rg + x[I_MA] * self._ra) / m

    def pressure(self, x: np.ndarray, volume_m3: float) -> float:
        """Absolute pressure (Pa) from the ideal-gas law."""
        return (x[I_MG] * self._rg + x[I_MA] * self._ra) * x[I_T] / volume_m3

    def internal_energy(self, x: np.ndarray) -> float:
        """Total sensible internal energy U (J) of the bag content."""
        t = x[I_T]
        return x[I_MG] * self.p.inflator_gas.u(t) + x[I_MA] * self.p.initial_gas.u(t)

    def gamma(self, x: np.ndarray) -> float:
        """Mixture heat-capacity ratio at the bag temperature."""
        t = x[I_T]
        m = x[I_MG] + x[I_MA]
        cv = (x[I_MG] * self.p.inflator_gas.cv(t) + x[I_MA] * self.p.initial_gas.cv(t)) / m
        return (cv + self.gas_constant(x)) / cv

    def outflow(self, x: np.ndarray, volume_m3: float, leak_area_m2: float) -> float:
        """Total outflow (kg/s): fabric (study law) plus vents (isentropic orifice)."""
        p = self.pressure(x, volume_m3)
        dp = p - self.p.ambient_pressure_pa
        if dp <= 0.0:
            return 0.0
        rho = (x[I_MG] + x[I_MA]) / volume_m3
        mdot = self.p.fabric_permeability * max(leak_area_m2, 0.0) * math.sqrt(2.0 * rho * dp)
        if self.p.vents:
            r, g = self.gas_constant(x), self.gamma(x)
            for vent in self.p.vents:
                mdot += orifice_mass_flow(vent.area_m2, vent.discharge_coefficient, p, x[I_T],
                                          r, g, self.p.ambient_pressure_pa)
        return mdot

    # --- dynamics -------------------------------------------------------------------------
    def derivatives(
        self, t_s: float, x: np.ndarray, volume_m3: float, dvdt_m3_per_s: float,
        leak_area_m2: float, heat_area_m2: float = 0.0,
    ) -> np.ndarray:
        """dx/dt of the full state (see module docstring) at time t."""
        return np.array(self._rates(t_s, x, volume_m3, dvdt_m3_per_s, leak_area_m2,
                                    heat_area_m2))

    def _rates(self, t_s: float, x, volume_m3: float, dvdt_m3_per_s: float,
               leak_area_m2: float, heat_area_m2: float) -> list[float]:
        """:meth:`derivatives` on a state of plain floats, as a list: the RK4 substeps run on
        Python floats (the same operations in the same order as on numpy's, so the same bits,
        without numpy's per-element overhead on a 9-vector)."""
        p_ = self.p
        mg, ma, temp = x[I_MG], x[I_MA], x[I_T]
        m = mg + ma
        yg, ya = mg / m, ma / m
        r = yg * self._rg + ya * self._ra
        p = m * r * temp / volume_m3
        mdot_in = p_.inflow(t_s)
        mdot_out = self.outflow(x, volume_m3, leak_area_m2)
        q = (p_.heat_transfer_coefficient_w_per_m2k * heat_area_m2
             * (temp - p_.ambient_temperature_k))
        gas_g, gas_a = p_.inflator_gas, p_.initial_gas
        ug = gas_g.u(temp)
        ua = gas_a.u(temp)
        cv = yg * gas_g.cv(temp) + ya * gas_a.cv(temp)
        work_rate = p * dvdt_m3_per_s
        dtemp = (mdot_in * (self._h_in - ug) - mdot_out * r * temp - work_rate - q) / (m * cv)
        h_mix = yg * (ug + self._rg * temp) + ya * (ua + self._ra * temp)
        return [mdot_in - yg * mdot_out, -ya * mdot_out, dtemp, mdot_in, mdot_out,
                mdot_in * self._h_in, mdot_out * h_mix, work_rate, q]

    #: Largest fraction of the gauge pressure the outflow may remove in one RK4 substep.
    MAX_GAUGE_FRACTION_PER_SUBSTEP = 0.02
    #: Most substeps per update (the √Δp law is stiff as Δp → 0). 32 gives the energy balance
    #: of 256 on the free bag and the extreme designs at a fraction of the cost (measured).
    MAX_SUBSTEPS = 32

    def substeps(self, t_s: float, x: np.ndarray, dt_s: float, volume_m3: float,
                 dvdt_m3_per_s: float, leak_area_m2: float) -> int:
        """How many RK4 substeps keep each substep's change of the gas state small.

        The fabric law ṁ = η·A·√(2ρΔp) has an unbounded derivative as Δp → 0, so a fixed
        step overshoots near ambient (high permeability, end of a deployment). The outflow
        removes gauge pressure at about γ·p·ṁ/m per second; the step is split so each substep
        removes at most 2 % of the gauge pressure, and adds at most 2 % of the bag's gas mass
        (a nearly empty bag filling fast), with at most MAX_SUBSTEPS substeps. A bag at or
        below ambient whose pressure an Euler predictor puts above ambient by the end of the
        step is judged at the predicted state: its outflow switches on within the step, a kink
        that a single RK4 step integrates to first order only.
        """
        m = x[I_MG] + x[I_MA]
        rate = max(self.p.inflow(t_s), self.p.inflow(t_s + dt_s)) / m  # 1/s, filling
        mdot = self.outflow(x, volume_m3, leak_area_m2)
        can_leak = self.p.fabric_permeability * leak_area_m2 > 0.0 or bool(self.p.vents)
        if mdot == 0.0 and can_leak:  # a sealed bag never switches its outflow on
            dx = self.derivatives(t_s, x, volume_m3, dvdt_m3_per_s, leak_area_m2)
            x_end = x + dt_s * dx
            v_end = max(volume_m3 + dt_s * dvdt_m3_per_s, 1e-12)
            if x_end[I_MG] + x_end[I_MA] > 0.0 and x_end[I_T] > 0.0:
                x, volume_m3, m = x_end, v_end, x_end[I_MG] + x_end[I_MA]
                mdot = self.outflow(x, volume_m3, leak_area_m2)
        if mdot > 0.0:
            p = self.pressure(x, volume_m3)
            gauge = p - self.p.ambient_pressure_pa
            rate = max(rate, self.gamma(x) * p * mdot / (m * gauge))  # 1/s, gauge decay
        n = math.ceil(dt_s * rate / self.MAX_GAUGE_FRACTION_PER_SUBSTEP)
        return max(1, min(n, self.MAX_SUBSTEPS))

    def step(
        self, t_s: float, x: np.ndarray, dt_s: float, volume_m3: float, dvdt_m3_per_s: float,
        leak_area_m2: float, heat_area_m2: float = 0.0,
    ) -> np.ndarray:
        """Advance the state by dt with RK4 (substepped where the outflow is stiff); the volume
        moves linearly at dV/dt."""
        n = self.substeps(t_s, x, dt_s, volume_m3, dvdt_m3_per_s, leak_area_m2)
        h = dt_s / n
        state = [float(v) for v in x]
        for i in range(n):
            state = self._rk4(t_s + i * h, state, h, volume_m3 + i * h * dvdt_m3_per_s,
                              dvdt_m3_per_s, leak_area_m2, heat_area_m2)
        return np.array(state)

    def _rk4(
        self, t_s: float, x: list[float], dt_s: float, volume_m3: float, dvdt_m3_per_s: float,
        leak_area_m2: float, heat_area_m2: float,
    ) -> list[float]:
        """One classic RK4 step on a state of plain floats."""
        v0 = volume_m3
        f = self._rates
        half = 0.5 * dt_s
        k1 = f(t_s, x, v0, dvdt_m3_per_s, leak_area_m2, heat_area_m2)
        vh = max(v0 + half * dvdt_m3_per_s, 1e-12)
        k2 = f(t_s + half, [a + half * k for a, k in zip(x, k1, strict=True)], vh,
               dvdt_m3_per_s, leak_area_m2, heat_area_m2)
        k3 = f(t_s + half, [a + half * k for a, k in zip(x, k2, strict=True)], vh,
               dvdt_m3_per_s, leak_area_m2, heat_area_m2)
        v1 = max(v0 + dt_s * dvdt_m3_per_s, 1e-12)
        k4 = f(t_s + dt_s, [a + dt_s * k for a, k in zip(x, k3, strict=True)], v1,
               dvdt_m3_per_s, leak_area_m2, heat_area_m2)
        sixth = dt_s / 6.0
        return [a + sixth * (b + 2.0 * c + 2.0 * d + e)
                for a, b, c, d, e in zip(x, k1, k2, k3, k4, strict=True)]

    # --- conservation checks --------------------------------------------------------------
    def mass_balance_error(self, x0: np.ndarray, x: np.ndarray) -> float:
        """|m − m0 − m_in + m_out| relative to the inflated mass (dimensionless)."""
        m0 = x0[I_MG] + x0[I_MA]
        m = x[I_MG] + x[I_MA]
        scale = max(x[I_MIN], m0)
        return abs(m - m0 - (x[I_MIN] - x0[I_MIN]) + (x[I_MOUT] - x0[I_MOUT])) / scale

    def energy_balance_error(self, x0: np.ndarray, x: np.ndarray) -> float:
        """|ΔU − (H_in − H_out − W − Q)| relative to the inflow enthalpy (dimensionless)."""
        du = self.internal_energy(x) - self.internal_energy(x0)
        d = x - x0
        flux = d[I_HIN] - d[I_HOUT] - d[I_W] - d[I_Q]
        scale = max(abs(d[I_HIN]), abs(d[I_W]), abs(du), 1e-30)
        return abs(du - flux) / scale
