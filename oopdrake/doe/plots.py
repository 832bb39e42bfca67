"""Design-Expert style graphs of a :class:`~oopdrake.doe.analysis.FitResult` (matplotlib, Agg).

Every function takes the fit and an output path, writes a PNG and returns the path. Surfaces are
the fitted model over two factors (actual units) with the other factors held at ``fixed``
values (default: their centre).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

from oopdrake.doe.analysis import FitResult  # noqa: E402
from oopdrake.errors import UserError  # noqa: E402

__all__ = [
    "contour_plot",
    "cube_plot",
    "half_normal_plot",
    "interaction_plot",
    "pareto_chart",
    "residual_plots",
    "sobol_chart",
    "surface_plot",
]

_POS, _NEG = "#d95f02", "#1b9e77"  # positive / negative effects
_POS_NEG_NOTE = "orange +, green -"


def _save(fig: plt.Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _label(key: str, labels: Mapping[str, str] | None) -> str:
    return (labels or {}).get(key, key)


def _check_pair(result: FitResult, x: str, y: str) -> None:
    for key in (x, y):
        if key not in result.factors:
            raise UserError(f"plot: unknown factor {key!r}; factors: {', '.join(result.keys)}")
    if x == y:
        raise UserError(f"plot: the two axes must be different factors (got {x!r} twice)")


def _held(result: FitResult, fixed: Mapping[str, float] | None, free: Sequence[str]) -> str:
    fixed = dict(fixed or {})
    result.coded_levels(fixed)  # validates the keys
    others = [k for k in result.keys if k not in free]
    parts = []
    for k in others:
        lo, hi = result.factors[k]
        parts.append(f"{k} = {fixed.get(k, 0.5 * (lo + hi)):.4g}")
    return ", ".join(parts)


def _grid(result: FitResult, x: str, y: str, fixed: Mapping[str, float] | None, n: int):
    xs = np.linspace(*result.factors[x], n)
    ys = np.linspace(*result.factors[y], n)
    gx, gy = np.meshgrid(xs, ys)
    levels = {k: v for k, v in (fixed or {}).items() if k not in (x, y)}
    levels.update({x: gx, y: gy})
    z = np.broadcast_to(result.predict(levels), gx.shape)
    return gx, gy, z


def half_normal_plot(result: FitResult, path: str | Path) -> Path:
    """Half-normal plot of the full-model |effects| with Lenth's ME and SME."""
    effects = sorted(result.screening, key=lambda e: abs(e.effect))
    m = len(effects)
    fig, ax = plt.subplots(figsize=(6, 5))
    if m:
        absval = np.array([abs(e.effect) for e in effects])
        q = stats.norm.ppf(0.5 + 0.5 * (np.arange(1, m + 1) - 0.5) / m)
        colors = [_POS if e.effect >= 0 else _NEG for e in effects]
        ax.scatter(absval, q, c=colors, edgecolors="k", zorder=3)
        for e, xv, yv in zip(effects, absval, q, strict=True):
            ax.annotate(e.term, (xv, yv), textcoords="offset points", xytext=(5, -3), fontsize=8)
        pse = result.lenth.pse
        if pse:
            xs = np.array([0.0, absval.max() * 1.05])
            ax.plot(xs, xs / pse, color="0.5", lw=1, label=f"PSE = {pse:.3g}")
        for value, name, style in ((result.lenth.me, "ME", "--"), (result.lenth.sme, "SME", ":")):
            if value is not None:
                ax.axvline(value, color="r", ls=style, lw=1.2, label=f"{name} = {value:.3g}")
        ax.set_ylim(0, max(q.max() * 1.1, 0.1))
        ax.set_xlim(left=0)
    ax.set_xlabel("|effect|")
    ax.set_ylabel("half-normal quantile")
    ax.set_title(f"Half-normal plot: {result.response}")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="lower right", fontsize=8)
    return _save(fig, path)


def pareto_chart(result: FitResult, path: str | Path) -> Path:
    """Pareto chart of |t| = |effect|/PSE with the t-value and Bonferroni limits.

    When Lenth's PSE is undefined or zero, the bars are |effect| and no limits are drawn.
    """
    lt = result.lenth
    effects = sorted(result.screening, key=lambda e: abs(e.effect), reverse=True)
    use_t = bool(lt.pse)
    values = [abs(e.effect) / lt.pse if use_t else abs(e.effect) for e in effects]
    fig, ax = plt.subplots(figsize=(max(5, 0.6 * len(effects) + 2), 4.5))
    pos = np.arange(len(effects))
    ax.bar(pos, values, color=[_POS if e.effect >= 0 else _NEG for e in effects],
           edgecolor="k")
    ax.set_xticks(pos, [e.term for e in effects], rotation=45 if len(effects) > 8 else 0)
    if use_t:
        for value, name, style in ((lt.t_crit, "t-value limit", "--"),
                                   (lt.t_bonferroni, "Bonferroni limit", ":")):
            if value is not None:
                ax.axhline(value, color="k", ls=style, lw=1.2, label=f"{name} {value:.3g}")
        ax.legend(fontsize=8)
        ax.set_ylabel("|t| = |effect| / PSE")
    else:
        ax.set_ylabel("|effect|")
    ax.set_title(f"Pareto chart: {result.response} ({_POS_NEG_NOTE})")
    return _save(fig, path)



def contour_plot(
    result: FitResult,
    path: str | Path,
    x: str,
    y: str,
    fixed: Mapping[str, float] | None = None,
    labels: Mapping[str, str] | None = None,
    n: int = 60,
) -> Path:
    """Contours of the fitted response over factors ``x`` and ``y`` (others at ``fixed``)."""
    _check_pair(result, x, y)
    held = _held(result, fixed, (x, y))
    gx, gy, z = _grid(result, x, y, fixed, n)
    fig, ax = plt.subplots(figsize=(6, 5))
    filled = ax.contourf(gx, gy, z, levels=12, cmap="viridis")
    lines = ax.contour(gx, gy, z, levels=12, colors="k", linewidths=0.5)
    ax.clabel(lines, fontsize=7, fmt="%.3g")
    fig.colorbar(filled, ax=ax, label=result.response)
    pts = result.data
    ax.scatter(pts[x], pts[y], c="w", edgecolors="k", s=25, zorder=3, label="runs")
    ax.set_xlabel(_label(x, labels))
    ax.set_ylabel(_label(y, labels))
    ax.set_title(f"{result.response}" + (f" at {held}" if held else ""), fontsize=10)
    return _save(fig, path)


def surface_plot(
    result: FitResult,
    path: str | Path,
    x: str,
    y: str,
    fixed: Mapping[str, float] | None = None,
    labels: Mapping[str, str] | None = None,
    n: int = 40,
) -> Path:
    """3-D surface of the fitted response over ``x`` and ``y`` (others at ``fixed``)."""
    _check_pair(result, x, y)
    held = _held(result, fixed, (x, y))
    gx, gy, z = _grid(result, x, y, fixed, n)
    fig = plt.figure(figsize=(7, 5.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(gx, gy, z, cmap="viridis", edgecolor="none", alpha=0.9)
    ax.set_xlabel(_label(x, labels))
    ax.set_ylabel(_label(y, labels))
    ax.set_zlabel(result.response)
    ax.set_title(f"{result.response}" + (f" at {held}" if held else ""), fontsize=10)
    return _save(fig, path)


def interaction_plot(
    result: FitResult,
    path: str | Path,
    x: str,
    trace: str,
    fixed: Mapping[str, float] | None = None,
    labels: Mapping[str, str] | None = None,
) -> Path:
    """Fitted response against ``x`` with one line per level (low/high) of ``trace``."""
    _check_pair(result, x, trace)
    held = _held(result, fixed, (x, trace))
    xs = np.linspace(*result.factors[x], 2)
    base = {k: v for k, v in (fixed or {}).items() if k not in (x, trace)}
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for level, style in zip(result.factors[trace], ("o-", "s--"), strict=True):
        ys = np.broadcast_to(result.predict({**base, x: xs, trace: level}), xs.shape)
        ax.plot(xs, ys, style, label=f"{trace} = {level:.4g}")
    ax.set_xlabel(_label(x, labels))
    ax.set_ylabel(result.response)
    ax.legend(title=_label(trace, labels), fontsize=8)
    ax.set_title(f"Interaction {x}:{trace}" + (f" at {held}" if held else ""), fontsize=10)
    return _save(fig, path)


def cube_plot(
    result: FitResult,
    path: str | Path,
    keys: Sequence[str] | None = None,
    fixed: Mapping[str, float] | None = None,
    labels: Mapping[str, str] | None = None,
) -> Path:
    """Predicted response at the eight corners of three factors (default: the first three)."""
    keys = list(keys) if keys is not None else result.keys[:3]
    if len(keys) != 3:
        raise UserError(f"cube plot: needs exactly three factors, got {len(keys)}")
    _check_pair(result, keys[0], keys[1])
    _check_pair(result, keys[1], keys[2])
    _check_pair(result, keys[0], keys[2])
    held = _held(result, fixed, keys)
    base = {k: v for k, v in (fixed or {}).items() if k not in keys}
    fig = plt.figure(figsize=(6.5, 6))
    ax = fig.add_subplot(projection="3d")
    corners = [(i, j, k) for k in (0, 1) for j in (0, 1) for i in (0, 1)]
    for a, b in [(p, q) for p in corners for q in corners if sum(
            abs(u - v) for u, v in zip(p, q, strict=True)) == 1 and p < q]:
        ax.plot(*zip(a, b, strict=True), color="0.4", lw=1)
    for corner in corners:
        levels = {**base}
        for key, bit in zip(keys, corner, strict=True):
            levels[key] = result.factors[key][bit]
        value = float(np.asarray(result.predict(levels)))
        ax.scatter(*corner, color="k", s=15)
        ax.text(*corner, f" {value:.4g}", fontsize=9)
    for setter, key in zip((ax.set_xticks, ax.set_yticks, ax.set_zticks), keys, strict=True):
        setter([0, 1], [f"{v:.3g}" for v in result.factors[key]])
    ax.set_xlabel(_label(keys[0], labels))
    ax.set_ylabel(_label(keys[1], labels))
    ax.set_zlabel(_label(keys[2], labels))
    ax.set_title(f"Cube plot: predicted {result.response}" + (f" at {held}" if held else ""),
                 fontsize=10)
    return _save(fig, path)


def sobol_chart(indices: Sequence, path: str | Path,
                labels: Mapping[str, str] | None = None) -> Path:
    """Bars of each factor's first-order and total Sobol' index with their 95 % half-widths
    (``indices``: :class:`oopdrake.doe.sensitivity.SobolIndex` objects)."""
    fig, ax = plt.subplots(figsize=(5.6, 3.2))
    y = np.arange(len(indices))
    ax.barh(y - 0.18, [i.first_order for i in indices], 0.36,
            xerr=[i.first_order_conf for i in indices], color=_NEG, label="first order S1")
    ax.barh(y + 0.18, [i.total for i in indices], 0.36, xerr=[i.total_conf for i in indices],
            color=_POS, label="total ST")
    ax.set_yticks(y, [_label(i.factor, labels) for i in indices])
    ax.invert_yaxis()
    ax.set_xlim(0.0, 1.05)
    ax.set_xlabel("share of the response's variance")
    ax.legend(loc="lower right", fontsize=8)
    return _save(fig, path)


def residual_plots(result: FitResult, diag, path: str | Path) -> Path:
    """Design-Expert's residual diagnostics in one figure: normal probability plot of the
    externally studentized residuals, residuals against predicted, and Cook's distance by run
    (``diag``: :class:`oopdrake.doe.rsm.Diagnostics`)."""
    fig, axes = plt.subplots(1, 3, figsize=(10.5, 3.3))
    r = np.asarray(diag.studentized, float)
    ok = np.isfinite(r)
    (theory, ordered), (slope, intercept, _) = stats.probplot(r[ok], dist="norm")
    axes[0].plot(ordered, theory, "o", color=_NEG, ms=4)
    axes[0].plot(slope * theory + intercept, theory, "-", color="0.5", lw=1)
    axes[0].set_xlabel("externally studentized residual")
    axes[0].set_ylabel("normal quantile")
    axes[0].set_title("Normal plot of residuals", fontsize=9)
    axes[1].plot(diag.predicted[ok], r[ok], "o", color=_NEG, ms=4)
    axes[1].axhline(0.0, color="0.5", lw=1)
    for limit in (-3.0, 3.0):
        axes[1].axhline(limit, color=_POS, lw=1, ls="--")
    axes[1].set_xlabel(f"predicted {result.response}")
    axes[1].set_ylabel("externally studentized residual")
    axes[1].set_title("Residuals vs predicted", fontsize=9)
    runs = np.arange(1, len(diag.cooks_distance) + 1)
    axes[2].bar(runs, np.nan_to_num(diag.cooks_distance), color=_NEG)
    axes[2].axhline(1.0, color=_POS, lw=1, ls="--")
    axes[2].set_xlabel("run (table order)")
    axes[2].set_ylabel("Cook's distance")
    axes[2].set_title("Cook's distance", fontsize=9)
    return _save(fig, path)
