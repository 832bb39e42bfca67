"""Ideal-gas thermodynamics of the airbag gases: NIST Shomate species data and Amagat mixtures.

Per species (N2, O2, CO2, H2O, Ar, He) the isobaric molar heat capacity is the NIST Chemistry
WebBook Shomate polynomial (t = T/1000 K)::

    cp°(T)          = A + B t + C t² + D t³ + E/t²                        [J/(mol K)]
    H°(T) − H°298.15 = 1000·(A t + B t²/2 + C t³/3 + D t⁴/4 − E/t + F − H)  [J/mol]

Conventions (all documented choices, checked in ``tests/test_thermo.py``):

* **Sensible enthalpy.** ``h_molar(T) = H°(T) − H°(298.15 K)``, exactly 0 at 298.15 K.  The
  published F constants give |H°(298.15) − H°298.15| ≤ 2.9 J/mol (CO2); the interval that holds
  298.15 K is shifted to make it exactly zero.
* **Continuity at range boundaries.**  NIST fits each range independently, so the published
  polynomials jump slightly at the boundaries.  Enthalpy is made exactly continuous by shifting
  the constant (F) of the ranges away from 298.15 K (shifts ≤ 6.1 J/mol, CO2 above 1200 K,
  including the 298.15 K anchoring; ≤ 0.015 % of H there; listed in
  ``Species.h_shifts_j_per_mol``).  cp is left as published: the jumps are
  ≤ 0.035 J/(mol K) (≤ 0.06 %, CO2 at 1200 K), listed in ``Species.cp_jumps``.  Together this
  keeps dh/dT = cp everywhere and u(T) strictly increasing and continuous, so T can be
  recovered from u without gaps.
* **Outside the covered range** (never NaN, never an error for 0 < T < ∞):
  below the lowest range, cp continues *linearly* with the slope of the lowest range at its
  lower end (C¹ continuation), floored at 2.5·R_u (the translational minimum of any ideal gas);
  above the highest range (6000 K) cp is *held constant* at its boundary value.  h is the exact
  integral of that cp, so dh/dT = cp holds on the extensions too.
* **H2O below 500 K.**  NIST has no gas-phase Shomate range below 500 K.  We fit a cubic
  cp = a0 + a1 t + a2 t² + a3 t³ on 200–500 K by least squares to the NIST-JANAF ideal-gas H2O
  table (Chase 1998, table H-064: 200, 298.15, 300, 400, 500 K), constrained to match the NIST
  500–1700 K range in value *and slope* at 500 K.  Max |cp − JANAF| = 0.0076 J/(mol K)
  (0.022 %, at 500 K, which is the NIST range's own offset from JANAF); H − H298 from the fit is
  within 1.1 J/mol of JANAF at 200, 300, 400, 500 K.  The fit is computed at import from the
  tabulated values below (``H2O_LOW_FIT``).

Mixtures: ideal-gas (Amagat/Dalton) mixing, cp_molar = Σ x_i cp_i; per kg by dividing by the
mixture molar mass.  cv = cp − R, γ = cp/cv, u = h − R·T with the same reference as h (so
u(298.15 K) = −R·298.15 K, du/dT = cv).

Speed: every species and mixture stores its cp and h as one Shomate-form polynomial per
temperature interval (mixture coefficients pre-combined over the union of the species
breakpoints).  A scalar call is a ``bisect`` plus a few float operations, no numpy; float in,
float out.  Array input takes the vectorised numpy path.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from oopdrake.errors import UserError

__all__ = [
    "AIR",
    "H2O_LOW_FIT",
    "INFLATOR_GAS",
    "R_UNIVERSAL",
    "SPECIES",
    "T_REF_K",
    "Mixture",
    "ShomateRange",
    "Species",
    "species",
]

#: Molar gas constant, J/(mol K) (CODATA 2018, exact: N_A·k_B).
R_UNIVERSAL: float = 8.314462618
#: Reference temperature of the sensible enthalpy, K.
T_REF_K: float = 298.15
#: Floor of the low-temperature cp extension: translational cp of an ideal gas, J/(mol K).
_CP_FLOOR: float = 2.5 * R_UNIVERSAL

_INF = math.inf


@dataclass(frozen=True)
class ShomateRange:
    """One published Shomate range: valid for t_min_k ≤ T ≤ t_max_k; A..H in NIST units."""

    t_min_k: float
    t_max_k: float
    A: float
    B: float
    C: float
    D: float
    E: float
    F: float
    G: float
    H: float
    source: str = "NIST Chemistry WebBook (Chase 1998, NIST-JANAF 4th ed.)"


def _r(lo: float, hi: float, *c: float, src: str | None = None) -> ShomateRange:
    if src is None:
        return ShomateRange(lo, hi, *c)
    return ShomateRange(lo, hi, *c, source=src)


# --------------------------------------------------------------------------------------------
# Species data.  Shomate coefficients A, B, C, D, E, F, G, H copied from the NIST Chemistry
# WebBook, "Gas Phase Heat Capacity (Shomate Equation)" (reference: Chase, 1998, J. Phys. Chem.
# Ref. Data Monograph 9).  Molar masses are the WebBook "Molecular weight" values (g/mol → kg/mol).
# Every coefficient is checked against the NIST-JANAF tables in tests/test_thermo.py
# (cp within 0.06 %, H − H298 within 5 J/mol at 298.15–6000 K).
# --------------------------------------------------------------------------------------------

# N2: https://webbook.nist.gov/cgi/cbook.cgi?ID=C7727379&Mask=1#Thermo-Gas (MW 28.0134)
_N2 = (
    _r(100.0, 500.0, 28.98641, 1.853978, -9.647459, 16.63537, 0.000117, -8.671914, 226.4168, 0.0),
    _r(500.0, 2000.0, 19.50583, 19.88705, -8.598535, 1.369784, 0.527601, -4.935202, 212.3900, 0.0),
    _r(2000.0, 6000.0, 35.51872, 1.128728, -0.196103, 0.014662, -4.553760, -18.97091, 224.9810,
       0.0),
)
# O2: https://webbook.nist.gov/cgi/cbook.cgi?ID=C7782447&Mask=1#Thermo-Gas (MW 31.9988)
_O2 = (
    _r(100.0, 700.0, 31.32234, -20.23531, 57.86644, -36.50624, -0.007374, -8.903471, 246.7945,
       0.0),
    _r(700.0, 2000.0, 30.03235, 8.772972, -3.988133, 0.788313, -0.741599, -11.32468, 236.1663, 0.0),
    _r(2000.0, 6000.0, 20.91111, 10.72071, -2.020498, 0.146449, 9.245722, 5.337651, 237.6185, 0.0),
)
# CO2: https://webbook.nist.gov/cgi/cbook.cgi?ID=C124389&Mask=1#Thermo-Gas (MW 44.0095)
_CO2 = (
    _r(298.0, 1200.0, 24.99735, 55.18696, -33.69137, 7.948387, -0.136638, -403.6075, 228.2431,
       -393.5224),
    _r(1200.0, 6000.0, 58.16639, 2.720074, -0.492289, 0.038844, -6.447293, -425.9186, 263.6125,
       -393.5224),
)
# H2O (gas): https://webbook.nist.gov/cgi/cbook.cgi?ID=C7732185&Mask=1#Thermo-Gas (MW 18.0153).
# No NIST gas range below 500 K: see H2O_LOW_FIT.
_H2O = (
    _r(500.0, 1700.0, 30.09200, 6.832514, 6.793435, -2.534480, 0.082139, -250.8810, 223.3967,
       -241.8264),
    _r(1700.0, 6000.0, 41.96426, 8.622053, -1.499780, 0.098119, -11.15764, -272.1797, 219.7809,
       -241.8264),
)
# Ar: https://webbook.nist.gov/cgi/cbook.cgi?ID=C7440371&Mask=1#Thermo-Gas (MW 39.948)
_AR = (
    _r(298.0, 6000.0, 20.78600, 2.825911e-7, -1.464191e-7, 1.092131e-8, -3.661371e-8, -6.197350,
       179.9990, 0.0),
)
# He: https://webbook.nist.gov/cgi/cbook.cgi?ID=C7440597&Mask=1#Thermo-Gas (MW 4.002602)
_HE = (
    _r(298.0, 6000.0, 20.78603, 4.850638e-10, -1.582916e-10, 1.525102e-11, 3.196347e-11,
       -6.197341, 151.3064, 0.0),
)

# NIST-JANAF Thermochemical Tables, 4th ed. (M. W. Chase, 1998), table H-064 "Water (H2O),
# ideal gas", https://janaf.nist.gov/tables/H-064.html: (T [K], Cp° [J/(mol K)]).  Source of the
# H2O fit below 500 K.
_JANAF_H2O_CP: tuple[tuple[float, float], ...] = (
    (200.0, 33.349),
    (298.15, 33.590),
    (300.0, 33.596),
    (400.0, 34.262),
    (500.0, 35.226),
)


def _fit_h2o_low() -> ShomateRange:
    """Cubic cp(t) on 200–500 K fitted to JANAF H2O, C¹-matched to the NIST range at 500 K."""
    upper = _H2O[0]
    tb = 0.5  # 500 K in kK
    cp_b = upper.A + upper.B * tb + upper.C * tb**2 + upper.D * tb**3 + upper.E / tb**2
    dcp_b = upper.B + 2 * upper.C * tb + 3 * upper.D * tb**2 - 2 * upper.E / tb**3  # per kK
    t = np.array([p[0] for p in _JANAF_H2O_CP]) / 1000.0
    y = np.array([p[1] for p in _JANAF_H2O_CP])
    x = np.vstack([t**k for k in range(4)]).T
    cons = np.array([[1.0, tb, tb**2, tb**3], [0.0, 1.0, 2 * tb, 3 * tb**2]])
    d = np.array([cp_b, dcp_b])
    # Equality-constrained least squares via the KKT system.
    kkt = np.block([[2 * x.T @ x, cons.T], [cons, np.zeros((2, 2))]])
    sol = np.linalg.solve(kkt, np.concatenate([2 * x.T @ y, d]))[:4]
    a0, a1, a2, a3 = (float(v) for v in sol)
    # F is set so that H°(298.15) − H°298.15 = 0 (the fit interval holds 298.15 K).
    t0 = T_REF_K / 1000.0
    f = -(a0 * t0 + a1 * t0**2 / 2 + a2 * t0**3 / 3 + a3 * t0**4 / 4)
    return ShomateRange(
        200.0, 500.0, a0, a1, a2, a3, 0.0, f, float("nan"), 0.0,
        source="least-squares fit to NIST-JANAF H-064 (200-500 K), C1-matched to NIST at 500 K",
    )


#: The fitted low-temperature H2O range (200–500 K); G (entropy) is not fitted (NaN).
H2O_LOW_FIT: ShomateRange = _fit_h2o_low()


# --------------------------------------------------------------------------------------------
# Piecewise polynomial machinery.  Each interval holds (c0, c1, c2, c3, c4, c5) with T in K:
#   cp(T) = c0 + c1 T + c2 T² + c3 T³ + c4 / T²
#   h(T)  = c0 T + c1 T²/2 + c2 T³/3 + c3 T⁴/4 − c4 / T + c5
# Interval i covers bp[i-1] ≤ T < bp[i] (bp[-1] = 0, bp[n] = ∞), found with bisect_right.
# --------------------------------------------------------------------------------------------

_Coef = tuple[float, float, float, float, float, float]


def _cp_of(c: _Coef, T: float) -> float:
    return c[0] + T * (c[1] + T * (c[2] + T * c[3])) + c[4] / (T * T)


def _dcp_of(c: _Coef, T: float) -> float:
    return c[1] + T * (2 * c[2] + 3 * c[3] * T) - 2 * c[4] / (T * T * T)


def _h_of(c: _Coef, T: float) -> float:
    return T * (c[0] + T * (c[1] / 2 + T * (c[2] / 3 + T * c[3] / 4))) - c[4] / T + c[5]


def _from_shomate(r: ShomateRange) -> _Coef:
    """Shomate (t = T/1000, kJ for H) → coefficients in T [K] and J/mol."""
    return (r.A, r.B / 1e3, r.C / 1e6, r.D / 1e9, r.E * 1e6, (r.F - r.H) * 1e3)


def _with_c5(c: _Coef, c5: float) -> _Coef:
    return (c[0], c[1], c[2], c[3], c[4], c5)


def _check_temperature_array(T: npt.ArrayLike) -> np.ndarray:
    a = np.asarray(T, dtype=float)
    if not np.all(np.isfinite(a) & (a > 0.0)):
        bad = a[~(np.isfinite(a) & (a > 0.0))].ravel()[0]
        raise UserError(f"temperature must be finite and > 0 K, got {bad!r}")
    return a


def _bad_temperature(T: object) -> UserError:
    return UserError(f"temperature must be finite and > 0 K, got {T!r}")


class _Piecewise:
    """cp and h as Shomate-form polynomials on temperature intervals (fast scalar + vectorised)."""

    __slots__ = ("_bp", "_bp_arr", "_cp_c", "_h_c", "_cp_arr", "_h_arr")

    def _init_pieces(self, breakpoints: list[float], coefs: list[_Coef]) -> None:
        assert len(coefs) == len(breakpoints) + 1
        self._bp = list(breakpoints)
        self._bp_arr = np.array(breakpoints, dtype=float)
        # Pre-divided coefficients for Horner evaluation.
        self._cp_c = [(c[0], c[1], c[2], c[3], c[4]) for c in coefs]
        self._h_c = [(c[0], c[1] / 2, c[2] / 3, c[3] / 4, c[4], c[5]) for c in coefs]
        self._cp_arr = np.array(self._cp_c, dtype=float)
        self._h_arr = np.array(self._h_c, dtype=float)

    def _cp_vec(self, T: npt.ArrayLike) -> np.ndarray | float:
        a = _check_temperature_array(T)
        c = self._cp_arr[np.searchsorted(self._bp_arr, a, side="right")]
        out = c[..., 0] + a * (c[..., 1] + a * (c[..., 2] + a * c[..., 3])) + c[..., 4] / (a * a)
        return float(out) if out.ndim == 0 else out

    def _h_vec(self, T: npt.ArrayLike) -> np.ndarray | float:
        a = _check_temperature_array(T)
        k = self._h_arr[np.searchsorted(self._bp_arr, a, side="right")]
        out = a * (k[..., 0] + a * (k[..., 1] + a * (k[..., 2] + a * k[..., 3]))) - k[..., 4] / a
        out = out + k[..., 5]
        return float(out) if out.ndim == 0 else out


FloatOrArray = float | np.ndarray


def _make_cp(doc: str):  # type: ignore[no-untyped-def]
    """A cp-type method (scalar fast path inlined) with its own docstring."""

    def cp(self: _Piecewise, T: float | npt.ArrayLike) -> FloatOrArray:
        if isinstance(T, (float, int)):
            if not 0.0 < T < _INF:
                raise _bad_temperature(T)
            c0, c1, c2, c3, c4 = self._cp_c[bisect_right(self._bp, T)]
            return c0 + T * (c1 + T * (c2 + T * c3)) + c4 / (T * T)
        return self._cp_vec(T)

    cp.__doc__ = doc
    return cp


def _make_h(doc: str):  # type: ignore[no-untyped-def]
    """An h-type method (scalar fast path inlined) with its own docstring."""

    def h(self: _Piecewise, T: float | npt.ArrayLike) -> FloatOrArray:
        if isinstance(T, (float, int)):
            if not 0.0 < T < _INF:
                raise _bad_temperature(T)
            k0, k1, k2, k3, k4, k5 = self._h_c[bisect_right(self._bp, T)]
            return T * (k0 + T * (k1 + T * (k2 + T * k3))) - k4 / T + k5
        return self._h_vec(T)

    h.__doc__ = doc
    return h


class Species(_Piecewise):
    """One ideal-gas species: ``cp_molar(T)`` J/(mol K), ``h_molar(T)`` = H°(T) − H°(298.15) J/mol.

    Both accept a float (returns float) or an array (returns an array).  The data ranges are
    ``t_min_k``..``t_max_k``; outside them see the module docstring (linear/constant cp).
    """

    __slots__ = (
        "name", "molar_mass", "ranges", "t_min_k", "t_max_k", "cp_jumps", "h_shifts_j_per_mol",
        "_coefs",
    )

    def __init__(self, name: str, molar_mass_kg_per_mol: float, ranges: tuple[ShomateRange, ...]):
        self.name = name
        #: Molar mass, kg/mol.
        self.molar_mass = float(molar_mass_kg_per_mol)
        self.ranges = tuple(sorted(ranges, key=lambda r: r.t_min_k))
        for a, b in zip(self.ranges[:-1], self.ranges[1:], strict=True):
            if a.t_max_k != b.t_min_k:
                raise ValueError(f"{name}: Shomate ranges are not contiguous at {a.t_max_k} K")
        self.t_min_k = self.ranges[0].t_min_k
        self.t_max_k = self.ranges[-1].t_max_k
        raw = [_from_shomate(r) for r in self.ranges]
        bps = [r.t_max_k for r in self.ranges[:-1]]

        # cp jumps at the published boundaries (documented, not removed).
        #: (T [K], cp_above − cp_below [J/(mol K)]) at each interior range boundary.
        self.cp_jumps = tuple(
            (T, _cp_of(raw[i + 1], T) - _cp_of(raw[i], T)) for i, T in enumerate(bps)
        )

        # Make h continuous: anchor the interval holding 298.15 K at h = 0, propagate outwards.
        k0 = next(i for i, r in enumerate(self.ranges) if r.t_min_k <= T_REF_K <= r.t_max_k)
        coefs = list(raw)
        coefs[k0] = _with_c5(raw[k0], raw[k0][5] - _h_of(raw[k0], T_REF_K))
        for i in range(k0 + 1, len(coefs)):
            T = bps[i - 1]
            coefs[i] = _with_c5(raw[i], raw[i][5] + _h_of(coefs[i - 1], T) - _h_of(raw[i], T))
        for i in range(k0 - 1, -1, -1):
            T = bps[i]
            coefs[i] = _with_c5(raw[i], raw[i][5] + _h_of(coefs[i + 1], T) - _h_of(raw[i], T))
        #: Shift applied to each published range's constant to make h continuous, J/mol.
        self.h_shifts_j_per_mol = tuple(c[5] - r[5] for c, r in zip(coefs, raw, strict=True))

        # Low extension: linear cp with the boundary slope, floored at 2.5 R_u.
        lo = coefs[0]
        tl = self.t_min_k
        cpl, s = _cp_of(lo, tl), _dcp_of(lo, tl)
        lin = (cpl - s * tl, s, 0.0, 0.0, 0.0, 0.0)
        lin = _with_c5(lin, _h_of(lo, tl) - _h_of(lin, tl))
        low_pieces: list[_Coef] = [lin]
        low_bps: list[float] = [tl]
        if s > 0.0 and lin[0] < _CP_FLOOR < cpl:
            tf = (_CP_FLOOR - lin[0]) / s
            flat = (_CP_FLOOR, 0.0, 0.0, 0.0, 0.0, 0.0)
            flat = _with_c5(flat, _h_of(lin, tf) - _h_of(flat, tf))
            low_pieces.insert(0, flat)
            low_bps.insert(0, tf)
        # High extension: constant cp.
        hi = coefs[-1]
        th = self.t_max_k
        flat_hi = (_cp_of(hi, th), 0.0, 0.0, 0.0, 0.0, 0.0)
        flat_hi = _with_c5(flat_hi, _h_of(hi, th) - _h_of(flat_hi, th))

        all_coefs = low_pieces + coefs + [flat_hi]
        all_bps = low_bps + bps + [th]
        self._coefs = all_coefs
        self._init_pieces(all_bps, all_coefs)

    cp_molar = _make_cp("Molar isobaric heat capacity cp°(T), J/(mol K).")
    h_molar = _make_h("Molar sensible enthalpy H°(T) − H°(298.15 K), J/mol.")

    def __repr__(self) -> str:
        return f"Species({self.name!r}, M={self.molar_mass} kg/mol)"


#: Known species by formula.
SPECIES: dict[str, Species] = {
    "N2": Species("N2", 28.0134e-3, _N2),
    "O2": Species("O2", 31.9988e-3, _O2),
    "CO2": Species("CO2", 44.0095e-3, _CO2),
    "H2O": Species("H2O", 18.0153e-3, (H2O_LOW_FIT, *_H2O)),
    "Ar": Species("Ar", 39.948e-3, _AR),
    "He": Species("He", 4.002602e-3, _HE),
}


def _known() -> str:
    return ", ".join(SPECIES)


def species(name: str) -> Species:
    """The species ``name`` (formula, e.g. "N2"); UserError listing the known ones otherwise."""
    try:
        return SPECIES[name]
    except (KeyError, TypeError):
        raise UserError(f"unknown gas species {name!r}; known species: {_known()}") from None


def _validated_fractions(fractions: Mapping[str, float], kind: str, normalize: bool
                         ) -> dict[str, float]:
    if not isinstance(fractions, Mapping) or not fractions:
        raise UserError(f"{kind} fractions must be a non-empty mapping of species to fractions")
    out: dict[str, float] = {}
    for name, value in fractions.items():
        species(name)  # raises for unknown species
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise UserError(f"{kind} fraction of {name} = {value!r} is not a number") from None
        if not math.isfinite(v):
            raise UserError(f"{kind} fraction of {name} = {value!r} is not finite")
        if v < 0.0:
            raise UserError(f"{kind} fraction of {name} = {v} is negative; must be in [0, 1]")
        out[name] = out.get(name, 0.0) + v
    total = sum(out.values())
    if normalize:
        if total <= 0.0:
            raise UserError(f"{kind} fractions sum to {total}; cannot normalise")
    elif abs(total - 1.0) > 1e-6:
        raise UserError(f"{kind} fractions sum to {total:.9g}, must sum to 1 (tolerance 1e-6)")
    return {k: v / total for k, v in out.items() if v > 0.0}


class Mixture(_Piecewise):
    """Ideal-gas mixture at fixed composition; specific properties per kg.

    ``cp``, ``cv`` J/(kg K); ``h``, ``u`` J/kg (sensible, h(298.15 K) = 0, u = h − R T);
    ``gamma`` dimensionless.  Float in → float out (fast path); array in → array out.
    Build with :meth:`from_mole_fractions` or :meth:`from_mass_fractions`.
    """

    __slots__ = ("name", "mole_fractions", "mass_fractions", "molar_mass", "R", "_u_c", "_u_arr",
                 "_cv_c")

    def __init__(self, mole_fractions: Mapping[str, float], name: str | None = None,
                 *, normalize: bool = False):
        x = _validated_fractions(mole_fractions, "mole", normalize)
        m = sum(xi * SPECIES[s].molar_mass for s, xi in x.items())
        #: Mole fractions (normalised, zero entries dropped).
        self.mole_fractions: dict[str, float] = x
        #: Mass fractions.
        self.mass_fractions: dict[str, float] = {
            s: xi * SPECIES[s].molar_mass / m for s, xi in x.items()
        }
        #: Mixture molar mass, kg/mol.
        self.molar_mass: float = m
        #: Specific gas constant, J/(kg K).
        self.R: float = R_UNIVERSAL / m
        self.name = name if name is not None else "+".join(f"{v:g} {k}" for k, v in x.items())

        # Union of breakpoints; combine species coefficients per interval (per kg).
        bps = sorted({b for s in x for b in SPECIES[s]._bp})
        reps = [bps[0] / 2] + [(a + b) / 2 for a, b in zip(bps[:-1], bps[1:], strict=True)]
        reps.append(bps[-1] + 1.0)
        coefs: list[_Coef] = []
        for T in reps:
            acc = [0.0] * 6
            for s, xi in x.items():
                sp = SPECIES[s]
                c = sp._coefs[bisect_right(sp._bp, T)]
                for j in range(6):
                    acc[j] += xi * c[j]
            coefs.append(tuple(a / m for a in acc))  # type: ignore[arg-type]
        self._init_pieces(bps, coefs)
        r = self.R
        self._u_c = [(k[0] - r, k[1], k[2], k[3], k[4], k[5]) for k in self._h_c]
        self._u_arr = np.array(self._u_c, dtype=float)
        self._cv_c = [(c[0] - r, c[1], c[2], c[3], c[4]) for c in self._cp_c]

    # ---- constructors ------------------------------------------------------------------------
    @classmethod
    def from_mole_fractions(cls, fractions: Mapping[str, float], name: str | None = None,
                            *, normalize: bool = False) -> Mixture:
        """Mixture from mole fractions (must sum to 1 ± 1e-6 unless ``normalize=True``)."""
        return cls(fractions, name, normalize=normalize)

    @classmethod
    def from_mass_fractions(cls, fractions: Mapping[str, float], name: str | None = None,
                            *, normalize: bool = False) -> Mixture:
        """Mixture from mass fractions (must sum to 1 ± 1e-6 unless ``normalize=True``)."""
        w = _validated_fractions(fractions, "mass", normalize)
        n = {s: wi / SPECIES[s].molar_mass for s, wi in w.items()}
        tot = sum(n.values())
        return cls({s: v / tot for s, v in n.items()}, name, normalize=True)

    # ---- properties ---------------------------------------------------------------------------
    cp = _make_cp("Isobaric specific heat cp(T), J/(kg K).")
    h = _make_h("Sensible specific enthalpy h(T) = ∫ cp dT from 298.15 K, J/kg.")

    def u(self, T: float | npt.ArrayLike) -> FloatOrArray:
        """Specific internal energy u(T) = h(T) − R T, J/kg (same reference as h)."""
        if isinstance(T, (float, int)):
            if not 0.0 < T < _INF:
                raise _bad_temperature(T)
            k0, k1, k2, k3, k4, k5 = self._u_c[bisect_right(self._bp, T)]
            return T * (k0 + T * (k1 + T * (k2 + T * k3))) - k4 / T + k5
        a = _check_temperature_array(T)
        k = self._u_arr[np.searchsorted(self._bp_arr, a, side="right")]
        out = a * (k[..., 0] + a * (k[..., 1] + a * (k[..., 2] + a * k[..., 3]))) - k[..., 4] / a
        out = out + k[..., 5]
        return float(out) if out.ndim == 0 else out

    def cv(self, T: float | npt.ArrayLike) -> FloatOrArray:
        """Isochoric specific heat cv(T) = cp(T) − R, J/(kg K)."""
        if isinstance(T, (float, int)):
            if not 0.0 < T < _INF:
                raise _bad_temperature(T)
            c0, c1, c2, c3, c4 = self._cv_c[bisect_right(self._bp, T)]
            return c0 + T * (c1 + T * (c2 + T * c3)) + c4 / (T * T)
        return self._cp_vec(T) - self.R

    def gamma(self, T: float | npt.ArrayLike) -> FloatOrArray:
        """Ratio of specific heats γ(T) = cp/cv, dimensionless."""
        if isinstance(T, (float, int)):
            if not 0.0 < T < _INF:
                raise _bad_temperature(T)
            c0, c1, c2, c3, c4 = self._cp_c[bisect_right(self._bp, T)]
            cp = c0 + T * (c1 + T * (c2 + T * c3)) + c4 / (T * T)
            return cp / (cp - self.R)
        cp = self._cp_vec(T)
        return cp / (cp - self.R)

    def state(self, T: float) -> tuple[float, float, float, float]:
        """(cp, cv, h, u) at scalar T in one interval lookup: J/(kg K), J/(kg K), J/kg, J/kg."""
        T = float(T)
        if not 0.0 < T < _INF:
            raise _bad_temperature(T)
        i = bisect_right(self._bp, T)
        c0, c1, c2, c3, c4 = self._cp_c[i]
        cp = c0 + T * (c1 + T * (c2 + T * c3)) + c4 / (T * T)
        k0, k1, k2, k3, k4, k5 = self._h_c[i]
        h = T * (k0 + T * (k1 + T * (k2 + T * k3))) - k4 / T + k5
        r = self.R
        return cp, cp - r, h, h - r * T

    def cp_molar(self, T: float | npt.ArrayLike) -> FloatOrArray:
        """Mixture molar cp(T), J/(mol K)."""
        return self.cp(T) * self.molar_mass

    def h_molar(self, T: float | npt.ArrayLike) -> FloatOrArray:
        """Mixture molar sensible enthalpy, J/mol."""
        return self.h(T) * self.molar_mass

    # ---- inversions ---------------------------------------------------------------------------
    def temperature_from_u(self, u: float, T_guess: float = 500.0) -> float:
        """Temperature K with u(T) = ``u`` J/kg (Newton on the strictly increasing u)."""
        return self._invert(self.u, self.cv, float(u), float(T_guess), "u")

    def temperature_from_h(self, h: float, T_guess: float = 500.0) -> float:
        """Temperature K with h(T) = ``h`` J/kg (Newton on the strictly increasing h)."""
        return self._invert(self.h, self.cp, float(h), float(T_guess), "h")

    def _invert(self, f, df, target: float, T: float, what: str) -> float:  # type: ignore[no-untyped-def]
        """Safeguarded Newton for f(T) = target, f strictly increasing with derivative df > 0."""
        if not math.isfinite(target):
            raise UserError(f"{what} = {target!r} J/kg is not finite")
        lo = 1e-6
        if target <= f(lo):
            raise UserError(f"{what} = {target} J/kg is below {what}(0 K) of {self.name}")
        hi = T if (math.isfinite(T) and T > lo) else 500.0
        while f(hi) < target:  # bracket [lo, hi]
            lo, hi = hi, 2.0 * hi
        T = hi if not lo < T < hi else T
        for _ in range(200):
            r = f(T) - target
            if r == 0.0:
                return T
            if r > 0.0:
                hi = T
            else:
                lo = T
            Tn = T - r / df(T)
            if not lo < Tn < hi:
                Tn = 0.5 * (lo + hi)
            if abs(Tn - T) <= 1e-13 * Tn or hi - lo <= 1e-13 * hi:
                return Tn
            T = Tn
        return T

    def __repr__(self) -> str:
        comp = ", ".join(f"{k!r}: {v:.6g}" for k, v in self.mole_fractions.items())
        return f"Mixture({{{comp}}}, M={self.molar_mass:.7g} kg/mol)"


#: Dry air by mole (N2 0.7808, O2 0.2095, Ar 0.0093; the 0.0004 of CO2 and traces omitted),
#: renormalised to sum to 1.
AIR: Mixture = Mixture.from_mole_fractions(
    {"N2": 0.7808, "O2": 0.2095, "Ar": 0.0093}, "air", normalize=True
)
#: Inflator gas of the study, mole fractions N2 0.4 / CO2 0.3 / H2O 0.3 (docs/study.md §2 reading).
INFLATOR_GAS: Mixture = Mixture.from_mole_fractions(
    {"N2": 0.4, "CO2": 0.3, "H2O": 0.3}, "inflator gas"
)
