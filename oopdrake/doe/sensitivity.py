"""Global sensitivity of a fitted response surface: Sobol' indices (SALib), no Drake.

The indices are computed on the fitted equation, not on the simulator: each factor is taken
uniform over its low–high range, Saltelli's sampling scheme evaluates the surface at
N·(k + 2) points, and SALib's estimator gives for each factor its first-order index S1 (the
share of the response's variance it causes alone) and its total index ST (alone and through
every interaction), each with a 95 % bootstrap half-width. ST − S1 is the share it has through
interactions only.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from oopdrake.errors import UserError

__all__ = ["SobolIndex", "sobol_indices"]

#: Base sample size N (a power of two, as Sobol' sequences want); N·(k + 2) evaluations.
DEFAULT_BASE_SAMPLES = 2**12


@dataclass(frozen=True)
class SobolIndex:
    """Sobol' indices of one factor (fractions of the response's variance)."""

    factor: str
    first_order: float
    total: float
    first_order_conf: float
    total_conf: float

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return dict(self.__dict__)


def sobol_indices(predict: Callable[[Mapping[str, np.ndarray]], np.ndarray],
                  factors: Mapping[str, tuple[float, float]],
                  base_samples: int = DEFAULT_BASE_SAMPLES, seed: int = 1) -> list[SobolIndex]:
    """First-order and total Sobol' indices of ``predict`` over uniform factor ranges.

    ``predict`` takes ``{key: array of actual values}`` and returns the response there (a
    :meth:`FitResult.predict`, for one). The same seed gives the same indices. A response that
    does not vary over the ranges has no variance to share: UserError.
    """
    from SALib.analyze import sobol as analyze
    from SALib.sample import sobol as sample

    keys = list(factors)
    if not keys:
        raise UserError("Sobol' indices need at least one factor")
    if base_samples < 2 or base_samples & (base_samples - 1):
        raise UserError(f"base_samples = {base_samples}: must be a power of two >= 2")
    problem = {"num_vars": len(keys), "names": keys,
               "bounds": [[float(lo), float(hi)] for lo, hi in factors.values()]}
    x = sample.sample(problem, base_samples, calc_second_order=False, seed=seed)
    y = np.asarray(predict({k: x[:, j] for j, k in enumerate(keys)}), dtype=float)
    y = np.broadcast_to(y, (x.shape[0],)).astype(float)
    if not np.all(np.isfinite(y)):
        raise UserError("the response surface is not finite over the factor ranges")
    if float(np.var(y)) <= 1e-24 * max(float(np.mean(y**2)), 1e-300):
        raise UserError("the response does not vary over the factor ranges: no variance to "
                        "apportion")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        result = analyze.analyze(problem, y, calc_second_order=False, seed=seed)
    return [SobolIndex(k, float(result["S1"][j]), float(result["ST"][j]),
                       float(result["S1_conf"][j]), float(result["ST_conf"][j]))
            for j, k in enumerate(keys)]
