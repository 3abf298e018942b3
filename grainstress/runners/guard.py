"""Numerical guards on every batch, before it is merged or written: a run never ends in silent NaNs.

Two checks, on the per-granule summaries a kernel returns (any model, any backend):

* every moment is finite (but the response-peak estimators, undefined where
  half of the response has no mass): a NaN or an infinity stops the run with
  the observable, the realisations and where it appeared;
* the vertical force still resolves its mean: where the standard deviation of
  w (``profile``) exceeds eps^(-1/2) times the nominal mean <w>_d (or that of
  u = w/<w>_d, ``hist_u``, exceeds eps^(-1/2)), a row sum of W sites carries a
  rounding error of order eps·std·√W, comparable to the mean itself, so the
  exact invariants (<w>(d) = d·w_g) and every normalised observable are lost
  to rounding.  eps^(-1/2) is 6.7e7 in float64 and 2.9e3 in float32; the
  scalar and tensorial models at any allowed disorder stay at O(1), the
  characteristics network without restarts passes it (its histogram "keeps
  broadening and never reaches a stationary shape", section 5.2).

The batch that fails is not written: the results file keeps every batch
completed before it.
"""
from __future__ import annotations

import numpy as np

from grainstress.io.verify import MAY_BE_UNDEFINED
from grainstress.observables.layout import MOMENT_DIMS
from grainstress.observables.moments import GRANULE, Moments

EPS = {"float32": float(np.finfo(np.float32).eps), "float64": float(np.finfo(np.float64).eps)}


class NumericalError(RuntimeError):
    """A batch's results are not finite, or rounding has swamped them."""


def check_batch(plan, granules, r0: int, r1: int) -> None:
    """Raise :class:`NumericalError` if the batch [r0, r1) is not finite or lost to rounding.

    ``granules``: the kernel's summaries, stacked (a dict of arrays with a leading granule axis)
    or one dict per granule.
    """
    if isinstance(granules, (list, tuple)):         # one dict per granule: give each its granule index
        for i, g in enumerate(granules):
            _check(plan, g, r0, r1, first=r0 // GRANULE + i)
    else:                                           # stacked: the leading axis is the granule
        _check(plan, granules, r0, r1, first=None)


def _where(key: str, index: list[int]) -> str:
    """Where in observable ``key`` an element is, by its dimensions: 'depth 532' (depths are 1-based),
    'lag index 3'; the bare index when the layout does not list the key."""
    dims = MOMENT_DIMS.get(key)
    if dims is None or len(dims) != len(index):
        return f"index {tuple(index)} of {key}"
    return ", ".join(f"depth {i + 1}" if d == "depth" else f"{d} index {i}" for d, i in zip(dims, index)) + f" of {key}"


def check_premerged(plan, nodes: list, std_max: dict, r0: int, r1: int) -> None:
    """:func:`check_batch` for a batch pre-merged on the device (``BatchResult.nodes`` and ``std_max``).

    A non-finite value in any granule is non-finite in the node it merges into (Chan's update
    propagates NaN and infinity), so finiteness is checked on the nodes (the message names the node's
    realisations); the rounding check runs on ``std_max``, the maximum over the batch's granules of
    each granule's standard deviation, so it fails exactly when one granule's would.
    """
    g = r0 // GRANULE
    for L, node in nodes:
        lo, hi = g * GRANULE, min(r1, (g + (1 << L)) * GRANULE) - 1
        for key, m in node.items():
            where = _first_non_finite(key, m)
            if where is not None:
                at = f" at {_where(key, where)}" if where else ""
                raise NumericalError(f"{key}: non-finite values (NaN or infinity) in realisations {lo}..{hi} "
                                     f"(granules {g}..{g + (1 << L) - 1}, merged on the device{at}); "
                                     f"{plan.instability_hint()}")
        g += 1 << L
    _check(plan, {}, r0, r1, None, stds={k: np.asarray(v)[None] for k, v in std_max.items()})


def _first_non_finite(key: str, m) -> list[int] | None:
    """The index of the first non-finite mean or M2 of the Moments ``m`` of ``key``, or None: also for a
    value that is not Moments, or an observable that may be undefined (``MAY_BE_UNDEFINED``)."""
    if not isinstance(m, Moments) or key.startswith(MAY_BE_UNDEFINED):
        return None
    with np.errstate(invalid="ignore"):
        bad = ~(np.isfinite(m.mean) & np.isfinite(m.m2))
    return [int(i) for i in np.argwhere(bad)[0]] if bad.any() else None


def _check(plan, granules: dict, r0: int, r1: int, first: int | None, stds: dict | None = None) -> None:
    for key, m in granules.items():
        where = _first_non_finite(key, m)
        if where is not None:
            granule = first if first is not None else r0 // GRANULE + where.pop(0)
            lo, hi = granule * GRANULE, min(r1, (granule + 1) * GRANULE) - 1
            at = f" at {_where(key, where)}" if where else ""
            raise NumericalError(f"{key}: non-finite values (NaN or infinity) in realisations {lo}..{hi} "
                                 f"(granule {granule}{at}); {plan.instability_hint()}")
    limit = EPS[plan.precision] ** -0.5
    nominal = np.abs(np.asarray(plan.nominal_means, dtype=np.float64))
    # (observable, the <w>_d it is relative to or None when already normalised, its depth axis)
    axes = (("profile", nominal, list(range(1, plan.height + 1))), ("hist_u", None, sorted(set(plan.hist_depths))))
    for key, scale, depths in axes:
        m = granules.get(key)
        if stds is not None:                        # per-granule standard deviations given (pre-merged)
            std = stds.get(key)
            if std is None:
                continue
        elif not isinstance(m, Moments):
            continue
        else:
            n = np.maximum(np.broadcast_to(m.n, m.mean.shape).astype(np.float64), 1.0)
            std = np.sqrt(np.maximum(m.m2, 0.0) / n)
        if scale is not None:
            if std.shape[-1] != scale.size:
                continue
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(scale > 0, std / scale, 0.0)
        else:
            ratio = std
        if (ratio > limit).any():
            where = np.argwhere(ratio > limit)[0]
            raise NumericalError(
                f"{key}: at depth {depths[int(where[-1])]} the vertical force fluctuates {float(ratio[tuple(where)]):.3g} times its "
                f"mean (realisations {r0}..{r1 - 1}), beyond the {limit:.3g} = eps^-1/2 that {plan.precision} "
                f"resolves: row sums lose the mean to rounding; {plan.instability_hint()}")
