"""Inflator mass-flow input: tabulated ṁ(t), the study's reference curve, tank-test inversion.

Units: time s, mass flow kg/s, mass kg, pressure Pa (absolute), volume m³, temperature K.

Study constants (docs/study.md §2): inflator gas temperature 728 K (the printed "7280 K" read as
728 K), composition N2/CO2/H2O = 0.4/0.3/0.3 by mole (``thermo.INFLATOR_GAS``), jet exit
velocity 508.8 m/s.  The two readings are consistent: the sound speed √(γ R T) of that gas at
728 K is 508.4 m/s with the thermo module's properties.

Tank-test inversion
-------------------
An inflator is fired into a closed rigid tank of volume V that initially holds a gas "a" (air
by default) at p0, T0, mass m_a = p0 V/(R_a T0).  The inflator gas "g" enters at a constant
temperature T_in, i.e. with constant specific enthalpy h_in = h_g(T_in).  Ideal-gas mixture,
uniform state, rigid walls, no work.

*Adiabatic* (``adiabatic=True``, the default).  The energy balance dU/dt = ṁ h_in with
U = m_a u_a(T) + m_g u_g(T) integrates exactly, because h_in is constant and m_g(0) = 0::

    m_a [u_a(T) − u_a(T0)] + m_g [u_g(T) − h_in] = 0                                   (1)
    p V = (m_a R_a + m_g R_g) T    ⇒    m_g(T) = (p V / T − m_a R_a) / R_g              (2)

Substituting (2) in (1) gives one scalar equation in T for each pressure sample; it has one
root (f < 0 below it, f > 0 above it), found by vectorised bisection over all samples.  Then
ṁ(t) = dm_g/dt.  No ODE is integrated, so there is no integration error; only the final
differentiation needs smoothing.  u_a, u_g use the full temperature-dependent cp of the thermo
module (u = h − R T, sensible reference 298.15 K; only differences of one gas enter (1)).

*Isothermal* (``adiabatic=False``): perfect heat exchange with the walls, T = T0, and (2) gives
m_g directly.  Real tank tests lie between the two; the adiabatic one is the usual reading.

*Constant properties* (:func:`mass_flow_constant_properties`): if the tank gas and the inflow
gas have the same constant cp, cv (u = cv T), (1)–(2) reduce to the classic
ṁ = V (dp/dt) / (γ R T_in).

Differentiation: m_g(t) (or p(t)) is differentiated with a Savitzky–Golay filter
(``scipy.signal.savgol_filter``, ``deriv=1``; default window 11 samples, cubic), which fits a
local cubic by least squares and differentiates it; it needs uniform sampling.  With
``smoothing_window=None`` a plain second-order finite difference (``numpy.gradient``) is used,
which also accepts non-uniform sampling.  Negative ṁ (noise) is clipped to 0 in the returned
curve.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.signal import savgol_filter

from oopdrake.errors import UserError
from oopdrake.gas import thermo
from oopdrake.gas.thermo import Mixture

__all__ = [
    "INFLATOR_GAS",
    "INFLATOR_JET_VELOCITY_M_PER_S",
    "INFLATOR_TEMPERATURE_K",
    "NOMINAL_FACTOR_A",
    "REFERENCE_BURN_S",
    "REFERENCE_DECAY_S",
    "REFERENCE_HOLD_S",
    "REFERENCE_N_POINTS",
    "REFERENCE_PEAK_KG_PER_S",
    "REFERENCE_RISE_EXPONENT",
    "REFERENCE_RISE_S",
    "MassFlowCurve",
    "TankTestInversion",
    "invert_tank_test",
    "mass_flow_constant_properties",
    "mass_flow_from_tank_test",
    "reference_curve",
    "reference_curve_shape",
]

#: Inflator gas temperature, K (docs/study.md §2: printed "7280 K", read as 728 K).
INFLATOR_TEMPERATURE_K: float = 728.0
#: Inflator gas composition (mole fractions N2 0.4, CO2 0.3, H2O 0.3; docs/study.md §2 reading).
INFLATOR_GAS: Mixture = thermo.INFLATOR_GAS
#: Jet exit velocity of the study's inflator, m/s (informational; ≈ sound speed at 728 K).
INFLATOR_JET_VELOCITY_M_PER_S: float = 508.8
#: Factor A of the nominal inflator (centre of the study's A range 1.4–9.0, docs/study.md §4).
NOMINAL_FACTOR_A: float = 5.2

# Reference curve (A = 1), calibrated with tools/calibrate_free_bag.py to the study's bag in
# three numbers (docs/study.md §3): the nominal free deployment (A = 5.2, B = 0.18 m, C = 0.005) is
# full (95 % of 3.44 L) at 20.0 ms and peaks at 168 kPa absolute, and in the vehicle the bag
# reaches full deployment between 20 and 35 ms. A bag held back by an occupant keeps growing as
# long as gas comes in, so the third number bounds the burn: it ends 26 ms after firing
# (assumption inside the study's window: with the face tension the TWG bags deploy at 23–34 ms;
# a 28 ms burn put the 6yo and the SID-IIs at 34.6 ms, a 30 ms one at 36 ms). With the bag
# filling at ambient pressure until its straps are taut, the first two then ask for a
# back-loaded burn: the mass flow rises as the cube of time (a progressive propellant grain
# whose burning surface grows), then burns out over a short half-cosine. Peak and rise were
# fitted; the decay is the rest of the burn.
# At A = 5.2 the inflator delivers 5.2 · peak · (rise/4 + decay/2) = 3.4 g.
#: Peak mass flow of the reference curve (A = 1), kg/s (calibrated).
REFERENCE_PEAK_KG_PER_S: float = 0.08644
#: Rise time from 0 to the peak, s (calibrated).
REFERENCE_RISE_S: float = 0.02159
#: Exponent of the rise, ṁ ∝ t^n (assumption: 3, a progressive burn; see above; with 2 the
#: free-bag numbers need a burnout under 2 ms at this burn end).
REFERENCE_RISE_EXPONENT: float = 3.0
#: Plateau duration at the peak, s (assumption: none, the grain burns out from its peak).
REFERENCE_HOLD_S: float = 0.0
#: End of the burn after firing, s (assumption: 26 ms, inside the study's 20–35 ms in-vehicle
#: deployment).
REFERENCE_BURN_S: float = 0.026
#: Half-cosine decay time from the peak to 0, s (the rest of the burn).
REFERENCE_DECAY_S: float = REFERENCE_BURN_S - REFERENCE_RISE_S - REFERENCE_HOLD_S
#: Number of table points of the reference curve.
REFERENCE_N_POINTS: int = 41


def _as_1d_finite(values: npt.ArrayLike, what: str) -> np.ndarray:
    try:
        a = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise UserError(f"{what} must be numbers") from None
    if a.ndim != 1:
        raise UserError(f"{what} must be a 1-D sequence, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise UserError(f"{what} must be finite (no NaN or inf)")
    return a


def _finite_scalar(x: object, what: str) -> float:
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise UserError(f"{what} = {x!r} is not a number") from None
    if not math.isfinite(v):
        raise UserError(f"{what} = {x!r} is not finite")
    return v


#: Times within this of a curve's first point are that point, s. A run's step times are sums
#: of the plant step, a few ulps off the fire time (399 · 5e-5 + 5e-5 = 0.020000000000000004),
#: and a ramp from 0 would otherwise deliver, in the step that ends at the fire time, a
#: round-off sliver of gas (3e-24 kg) in proportion to the inflator's scale: the state at the
#: fire time would then depend on the design (oopdrake.simulate.settled shares it).
TIME_SNAP_S = 1e-12


class MassFlowCurve:
    """Tabulated, piecewise-linear inflator mass flow ṁ(t) [kg/s] of time t [s].

    Linear between the points, 0 before the first and after the last point (a non-zero end
    value is a step).  Times must be strictly increasing, flows finite and ≥ 0.
    ``curve(t)`` takes a float (fast scalar path, returns float) or an array.
    """

    __slots__ = ("_t", "_m", "_s", "_cum", "_t_arr", "_m_arr", "_cum_arr", "_t0", "_t1")

    def __init__(self, times_s: Sequence[float] | npt.ArrayLike,
                 mdot_kg_per_s: Sequence[float] | npt.ArrayLike):
        t = _as_1d_finite(times_s, "mass-flow curve times_s")
        m = _as_1d_finite(mdot_kg_per_s, "mass-flow curve mdot_kg_per_s")
        if t.size != m.size:
            raise UserError(
                f"mass-flow curve: times_s has {t.size} points but mdot_kg_per_s has {m.size}"
            )
        if t.size < 2:
            raise UserError("mass-flow curve needs at least 2 points")
        if np.any(np.diff(t) <= 0.0):
            i = int(np.argmax(np.diff(t) <= 0.0))
            raise UserError(
                f"mass-flow curve times_s must be strictly increasing: "
                f"t[{i}] = {t[i]} s, t[{i + 1}] = {t[i + 1]} s"
            )
        if np.any(m < 0.0):
            i = int(np.argmax(m < 0.0))
            raise UserError(f"mass-flow curve mdot_kg_per_s[{i}] = {m[i]} kg/s is negative")
        self._t_arr = t.copy()
        self._m_arr = m.copy()
        self._t_arr.flags.writeable = False
        self._m_arr.flags.writeable = False
        cum = np.concatenate([[0.0], np.cumsum(np.diff(t) * (m[1:] + m[:-1]) / 2.0)])
        cum.flags.writeable = False
        self._cum_arr = cum
        self._t = t.tolist()
        self._m = m.tolist()
        self._s = (np.diff(m) / np.diff(t)).tolist() + [0.0]
        self._cum = cum.tolist()
        self._t0 = self._t[0]
        self._t1 = self._t[-1]

    # ---- evaluation ---------------------------------------------------------------------------
    def __call__(self, t: float | npt.ArrayLike) -> float | np.ndarray:
        """Mass flow at time ``t`` [s], kg/s."""
        if isinstance(t, (float, int)):
            if abs(t - self._t0) <= TIME_SNAP_S:
                t = self._t0
            if self._t0 <= t <= self._t1:
                i = bisect_right(self._t, t) - 1
                return self._m[i] + self._s[i] * (t - self._t[i])
            if t == t:  # outside the table (finite or ±inf)
                return 0.0
            raise UserError(f"mass-flow curve evaluated at t = {t!r}")
        a = np.asarray(t, dtype=float)
        if np.any(np.isnan(a)):
            raise UserError("mass-flow curve evaluated at NaN time")
        a = np.where(np.abs(a - self._t0) <= TIME_SNAP_S, self._t0, a)
        out = np.interp(a, self._t_arr, self._m_arr, left=0.0, right=0.0)
        return float(out) if out.ndim == 0 else out

    def cumulative_mass(self, t: float | npt.ArrayLike) -> float | np.ndarray:
        """Mass delivered from −∞ to ``t`` [s], kg (exact integral of the linear pieces)."""
        a = np.asarray(t, dtype=float)
        if np.any(np.isnan(a)):
            raise UserError("mass-flow curve integrated to NaN time")
        a = np.where(np.abs(a - self._t0) <= TIME_SNAP_S, self._t0, a)
        tt = np.clip(a, self._t_arr[0], self._t_arr[-1])
        i = np.clip(np.searchsorted(self._t_arr, tt, side="right") - 1, 0, len(self._t) - 2)
        t_i = self._t_arr[i]
        m_i = self._m_arr[i]
        slope = (self._m_arr[i + 1] - m_i) / (self._t_arr[i + 1] - t_i)
        dt = tt - t_i
        out = self._cum_arr[i] + dt * (m_i + 0.5 * slope * dt)
        return float(out) if out.ndim == 0 else out

    def mass_between(self, t0_s: float, t1_s: float) -> float:
        """Exact ∫ ṁ dt from ``t0_s`` to ``t1_s`` [s], kg (negative if t1 < t0)."""
        a = _finite_scalar(t0_s, "mass_between t0_s")
        b = _finite_scalar(t1_s, "mass_between t1_s")
        return float(self.cumulative_mass(b)) - float(self.cumulative_mass(a))

    def total_mass(self) -> float:
        """Total mass delivered by the curve, kg."""
        return self._cum[-1]

    def scaled(self, factor: float) -> MassFlowCurve:
        """The curve with ṁ multiplied by ``factor`` (the study's factor A; must be > 0)."""
        f = _finite_scalar(factor, "mass-flow scale factor")
        if f <= 0.0:
            raise UserError(f"mass-flow scale factor = {f} must be > 0")
        return MassFlowCurve(self._t_arr, self._m_arr * f)

    # ---- accessors ----------------------------------------------------------------------------
    @property
    def times_s(self) -> np.ndarray:
        """Table times, s (read-only array)."""
        return self._t_arr

    @property
    def mdot_kg_per_s(self) -> np.ndarray:
        """Table mass flows, kg/s (read-only array)."""
        return self._m_arr

    @property
    def t_start_s(self) -> float:
        """First table time, s."""
        return self._t0

    @property
    def t_end_s(self) -> float:
        """Last table time, s (ṁ = 0 after it)."""
        return self._t1

    @property
    def peak_kg_per_s(self) -> float:
        """Largest tabulated mass flow, kg/s."""
        return float(self._m_arr.max())

    def __repr__(self) -> str:
        return (
            f"MassFlowCurve({len(self._t)} points, t = {self._t0:g}..{self._t1:g} s, "
            f"peak {self.peak_kg_per_s:.4g} kg/s, total {self.total_mass() * 1e3:.4g} g)"
        )


# --------------------------------------------------------------------------------------------
# Reference curve
# --------------------------------------------------------------------------------------------


def reference_curve_shape(peak_kg_per_s: float, t_rise_s: float, t_hold_s: float,
                          t_decay_s: float, n_points: int,
                          rise_exponent: float = 1.0) -> MassFlowCurve:
    """Rise–plateau–burnout inflator curve sampled to a table of ``n_points`` points.

    ṁ rises from 0 at t = 0 to ``peak_kg_per_s`` at ``t_rise_s`` as peak·(t/t_rise)^n
    (n = ``rise_exponent``, 1 for a linear ramp), stays at the peak for ``t_hold_s`` (may be 0),
    then decays to 0 over ``t_decay_s`` as a half cosine, ṁ = peak·(1 + cos(π τ))/2 with
    τ ∈ [0, 1] (zero slope at both ends of the decay).
    The continuous shape delivers peak·(t_rise/(n+1) + t_hold + t_decay/2) kg; the table is
    exact at the corners and differs by O(n_points⁻²) along the curved parts.  n_points ≥ 5.
    """
    peak = _finite_scalar(peak_kg_per_s, "reference curve peak_kg_per_s")
    rise = _finite_scalar(t_rise_s, "reference curve t_rise_s")
    hold = _finite_scalar(t_hold_s, "reference curve t_hold_s")
    decay = _finite_scalar(t_decay_s, "reference curve t_decay_s")
    exponent = _finite_scalar(rise_exponent, "reference curve rise_exponent")
    if peak <= 0.0:
        raise UserError(f"reference curve peak_kg_per_s = {peak} must be > 0")
    if rise <= 0.0 or decay <= 0.0:
        raise UserError(
            f"reference curve t_rise_s = {rise} and t_decay_s = {decay} must be > 0"
        )
    if hold < 0.0:
        raise UserError(f"reference curve t_hold_s = {hold} must be >= 0")
    if not 1.0 <= exponent <= 4.0:
        raise UserError(f"reference curve rise_exponent = {exponent} is outside [1, 4]")
    if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)):
        raise UserError(f"reference curve n_points = {n_points!r} must be an integer")
    if n_points < 5:
        raise UserError(f"reference curve n_points = {n_points} must be >= 5")
    n_hold = 1 if hold > 0.0 else 0
    # A linear ramp is exact with its two corners; a curved rise shares the points evenly.
    n_rise = 2 if exponent == 1.0 else (int(n_points) - n_hold) // 2 + 1
    t_rise = np.linspace(0.0, rise, n_rise)
    knots_t = list(t_rise) + ([rise + hold] if n_hold else [])
    knots_m = list(peak * (t_rise / rise) ** exponent) + ([peak] if n_hold else [])
    n_decay = int(n_points) - len(knots_t)  # decay samples after its start
    tau = np.linspace(0.0, 1.0, n_decay + 1)[1:]
    t_dec = knots_t[-1] + decay * tau
    m_dec = peak * 0.5 * (1.0 + np.cos(np.pi * tau))
    m_dec[-1] = 0.0
    return MassFlowCurve(np.concatenate([knots_t, t_dec]), np.concatenate([knots_m, m_dec]))


def reference_curve() -> MassFlowCurve:
    """The reference curve that factor A multiplies (A = 5.2 is the study's nominal inflator)."""
    return reference_curve_shape(REFERENCE_PEAK_KG_PER_S, REFERENCE_RISE_S, REFERENCE_HOLD_S,
                                 REFERENCE_DECAY_S, REFERENCE_N_POINTS, REFERENCE_RISE_EXPONENT)


# --------------------------------------------------------------------------------------------
# Tank-test inversion
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TankTestInversion:
    """Result of :func:`invert_tank_test` (arrays on the input time samples)."""

    #: Sample times, s.
    t_s: np.ndarray
    #: Inflator gas mass in the tank, kg.
    gas_mass_kg: np.ndarray
    #: Tank gas temperature, K.
    temperature_k: np.ndarray
    #: dm_g/dt before clipping, kg/s (may be slightly negative from noise).
    mdot_raw_kg_per_s: np.ndarray
    #: The mass-flow curve (negative values clipped to 0).
    curve: MassFlowCurve


def _check_trace(t_s: npt.ArrayLike, p_tank_pa: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    t = _as_1d_finite(t_s, "tank test t_s")
    p = _as_1d_finite(p_tank_pa, "tank test p_tank_pa")
    if t.size != p.size:
        raise UserError(f"tank test: t_s has {t.size} samples but p_tank_pa has {p.size}")
    if t.size < 3:
        raise UserError("tank test needs at least 3 samples")
    if np.any(np.diff(t) <= 0.0):
        raise UserError("tank test t_s must be strictly increasing")
    if np.any(p <= 0.0):
        raise UserError("tank test p_tank_pa must be absolute pressures > 0 Pa")
    return t, p


def _derivative(t: np.ndarray, y: np.ndarray, window: int | None, polyorder: int) -> np.ndarray:
    """dy/dt by Savitzky–Golay (uniform sampling) or numpy.gradient (window None)."""
    if window is None:
        return np.gradient(y, t, edge_order=2)
    if isinstance(window, bool) or not isinstance(window, (int, np.integer)):
        raise UserError(f"smoothing_window = {window!r} must be an odd integer or None")
    if window % 2 == 0 or window < 3:
        raise UserError(f"smoothing_window = {window} must be odd and >= 3")
    if window > t.size:
        raise UserError(f"smoothing_window = {window} exceeds the {t.size} samples")
    if not 0 < polyorder < window:
        raise UserError(f"smoothing_polyorder = {polyorder} must be in [1, smoothing_window)")
    dt = np.diff(t)
    h = (t[-1] - t[0]) / (t.size - 1)
    if np.max(np.abs(dt - h)) > 1e-6 * h:
        raise UserError(
            "Savitzky-Golay smoothing needs uniformly sampled t_s; resample the trace or "
            "pass smoothing_window=None"
        )
    return savgol_filter(y, window, polyorder, deriv=1, delta=h, mode="interp")


def invert_tank_test(
    t_s: npt.ArrayLike,
    p_tank_pa: npt.ArrayLike,
    tank_volume_m3: float,
    gas: Mixture,
    inflow_temperature_k: float,
    initial_pressure_pa: float | None = None,
    initial_temperature_k: float = 293.15,
    adiabatic: bool = True,
    *,
    initial_gas: Mixture = thermo.AIR,
    smoothing_window: int | None = 11,
    smoothing_polyorder: int = 3,
) -> TankTestInversion:
    """Inflator gas mass, tank temperature and ṁ(t) from a tank pressure trace.

    ``t_s`` s, ``p_tank_pa`` absolute Pa, ``tank_volume_m3`` m³; the inflator gas ``gas`` enters
    at ``inflow_temperature_k``; the tank initially holds ``initial_gas`` at
    ``initial_pressure_pa`` (None: the first pressure sample; must be ≥ 1 kPa, which rejects
    gauge-pressure traces) and ``initial_temperature_k``.
    Model: see the module docstring (adiabatic energy integral, or isothermal).
    """
    t, p = _check_trace(t_s, p_tank_pa)
    vol = _finite_scalar(tank_volume_m3, "tank_volume_m3")
    t_in = _finite_scalar(inflow_temperature_k, "inflow_temperature_k")
    t0 = _finite_scalar(initial_temperature_k, "initial_temperature_k")
    p0 = float(p[0]) if initial_pressure_pa is None else _finite_scalar(
        initial_pressure_pa, "initial_pressure_pa")
    if vol <= 0.0:
        raise UserError(f"tank_volume_m3 = {vol} must be > 0")
    if t_in <= 0.0 or t0 <= 0.0:
        raise UserError("inflow_temperature_k and initial_temperature_k must be > 0 K")
    if p0 < 1e3:
        raise UserError(
            f"initial tank pressure {p0} Pa is below 1 kPa: pass absolute pressures in Pa "
            "(a gauge-pressure trace starts near 0)"
        )
    if not isinstance(gas, Mixture) or not isinstance(initial_gas, Mixture):
        raise UserError("gas and initial_gas must be thermo.Mixture objects")

    r_a, r_g = initial_gas.R, gas.R
    m_a = p0 * vol / (r_a * t0)
    pv = p * vol
    if adiabatic:
        h_in = gas.h(t_in)
        u_a0 = initial_gas.u(t0)

        def resid(temp: np.ndarray) -> np.ndarray:
            m_g = (pv / temp - m_a * r_a) / r_g
            return m_a * (initial_gas.u(temp) - u_a0) + m_g * (gas.u(temp) - h_in)

        # Bracket: at hi = max(T where m_g = 0, T0), f >= 0 (f = m_a Δu_a >= 0 if p >= p0; if
        # p < p0, m_g(T0) < 0 and u_g(T0) < h_in give f > 0); at 1 K, m_g >> 0 and f < 0.
        lo = np.full_like(p, 1.0)
        hi = np.maximum(pv / (m_a * r_a), t0)
        if np.any(resid(lo) >= 0.0) or np.any(resid(hi) < 0.0):
            raise UserError("tank test: no tank temperature satisfies the energy balance; "
                            "check the pressure units (absolute Pa), volume and temperatures")
        for _ in range(200):  # vectorised bisection; f < 0 below the root, f > 0 above
            mid = 0.5 * (lo + hi)
            pos = resid(mid) > 0.0
            hi = np.where(pos, mid, hi)
            lo = np.where(pos, lo, mid)
            if np.max((hi - lo) / hi) < 1e-14:
                break
        temp = 0.5 * (lo + hi)
    else:
        temp = np.full_like(p, t0)
    m_g = (pv / temp - m_a * r_a) / r_g
    mdot = _derivative(t, m_g, smoothing_window, smoothing_polyorder)
    curve = MassFlowCurve(t, np.clip(mdot, 0.0, None))
    return TankTestInversion(t, m_g, temp, mdot, curve)


def mass_flow_from_tank_test(
    t_s: npt.ArrayLike,
    p_tank_pa: npt.ArrayLike,
    tank_volume_m3: float,
    gas: Mixture,
    inflow_temperature_k: float,
    initial_pressure_pa: float | None = None,
    initial_temperature_k: float = 293.15,
    adiabatic: bool = True,
    *,
    initial_gas: Mixture = thermo.AIR,
    smoothing_window: int | None = 11,
    smoothing_polyorder: int = 3,
) -> MassFlowCurve:
    """Mass-flow curve ṁ(t) from a tank test; see :func:`invert_tank_test` for the arguments."""
    return invert_tank_test(
        t_s, p_tank_pa, tank_volume_m3, gas, inflow_temperature_k, initial_pressure_pa,
        initial_temperature_k, adiabatic, initial_gas=initial_gas,
        smoothing_window=smoothing_window, smoothing_polyorder=smoothing_polyorder,
    ).curve


def mass_flow_constant_properties(
    t_s: npt.ArrayLike,
    p_tank_pa: npt.ArrayLike,
    tank_volume_m3: float,
    gas: Mixture,
    inflow_temperature_k: float,
    *,
    gamma: float | None = None,
    smoothing_window: int | None = 11,
    smoothing_polyorder: int = 3,
) -> MassFlowCurve:
    """Classic constant-property inversion ṁ = V (dp/dt) / (γ R T_in) [kg/s].

    γ defaults to ``gas.gamma(inflow_temperature_k)``; R is ``gas.R``.  Exact when the tank gas
    and the inflow gas are the same calorically perfect gas and the tank is adiabatic.
    """
    t, p = _check_trace(t_s, p_tank_pa)
    vol = _finite_scalar(tank_volume_m3, "tank_volume_m3")
    t_in = _finite_scalar(inflow_temperature_k, "inflow_temperature_k")
    if vol <= 0.0 or t_in <= 0.0:
        raise UserError("tank_volume_m3 and inflow_temperature_k must be > 0")
    g = gas.gamma(t_in) if gamma is None else _finite_scalar(gamma, "gamma")
    if g <= 1.0:
        raise UserError(f"gamma = {g} must be > 1")
    dpdt = _derivative(t, p, smoothing_window, smoothing_polyorder)
    mdot = vol * dpdt / (g * gas.R * t_in)
    return MassFlowCurve(t, np.clip(mdot, 0.0, None))
