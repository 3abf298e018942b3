"""One comparison of a simulated curve with theory, and its pass/fail verdict.

A :class:`Comparison` holds a simulated curve, its standard error, the theory on the same points
and what the theory is allowed to miss.  The standard errors come from the spread between
independent realisations (or between granules of 32 realisations, :mod:`grainstress.observables.histogram`
for P(u)); never from counts pooled over the correlated sites of one silo.

**Verdict** (the tolerance of every comparison).  A comparison of n points passes when at every point

    |sim - theory| <= z·err + allow + rounding,

* ``z``: the two-sided Bonferroni quantile at family-wise level :data:`ALPHA` = 1e-3 over the n
  points, Student's t with the error's degrees of freedom ``dof`` (the independent samples behind
  ``err``, minus one; normal when ``dof`` is None).  Bonferroni holds whatever the correlations
  between the points (neighbouring sites of one response, successive depths of one profile are
  strongly correlated, so a χ² over them has no known number of degrees of freedom): a correct
  theory fails by chance with probability <= 1e-3 per comparison.
* ``allow``: what the theory leaves out, stated with its source in the comparison's ``allow_source``
  (a finite-depth correction's measured uncertainty, a lattice-vs-continuum bound, ...); zero for
  results exact on the lattice.
* ``rounding``: (N + 2)·ε·√H·max|theory| (ε of the run's precision, N legs, H rows): the bound of
  float rounding accumulated along H rows (tests/models/q/test_tall_silo_float32.py).

A comparison with fewer than :data:`MIN_DOF` degrees of freedom behind its error is not checked
(its t quantile is too wide to test anything).

The t quantile assumes near-Gaussian sample means.  A quantity whose per-realisation values are
strongly skewed (one site of a response: rare large values) has a heavier negative tail of its t
statistic with a few hundred realisations, the mean and its estimated error being low together:
measured on the 2D q-model's response (64 × 48, 640 realisations, 12 seeds) the worst pull of
28 sites ranged over -1.1 .. -3.9 against +1.2 .. +2.9 (Bonferroni 4.29); on a 32² layer of the
2+1-D model with 256 realisations a site reached -4.70 against 4.67 (1 of 16 seeds), while its
annulus averages stayed below 2.1.  Compare such quantities averaged over sites, or with more
realisations.

This module imports no model and no registry, so that every model's ``compare.py`` can build its
comparisons from it (:mod:`grainstress.compare` collects them through the registry); the pieces
the models share are here too: :func:`conservation_profile` and :func:`reference_state`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

ALPHA = 1e-3
"""Family-wise probability that a correct theory fails one comparison by chance."""

MIN_DOF = 4
"""Fewest degrees of freedom behind an error bar for a comparison to be checked: t_3 at the
Bonferroni level of ~40 points is ~40σ, which tests nothing."""


@dataclass(frozen=True)
class Verdict:
    """``passed``: True, False, or None (not checked, ``reason`` says why); ``worst``: the largest
    excess |sim - theory| - allow - rounding over the points, in units of err; ``z``: the threshold."""

    passed: bool | None
    worst: float
    z: float
    points: int
    reason: str = ""

    @property
    def word(self) -> str:
        return {True: "PASS", False: "FAIL", None: "n/a"}[self.passed]


@dataclass
class Comparison:
    """Simulation ``sim`` ± ``err`` against ``theory`` on points ``x`` (arrays of one shape).

    ``exact``: exact on the lattice (an ``allow`` is then a rigorous bound on an estimator's bias, as
    for the tensorial peaks) or asymptotic (``allow``: what the limit leaves out); ``dof``: degrees of
    freedom of ``err`` (None: known, or from so many samples that the normal law applies);
    ``allow``: the theory's allowance per point (same units as ``sim``) and ``allow_source`` what
    it stands for; ``rounding``: relative rounding allowance (times max|theory|); ``mask``: the
    points compared (default all finite ones); ``err_source``: where the error bars come from.
    """

    name: str
    label: str            # what theory: equation label and conditions
    x: np.ndarray
    xlabel: str
    sim: np.ndarray
    err: np.ndarray
    theory: np.ndarray
    exact: bool
    mask: np.ndarray | None = None
    dof: int | None = None
    allow: np.ndarray | float = 0.0
    allow_source: str = ""
    rounding: float = 0.0
    err_source: str = "spread between realisations"
    alpha: float = ALPHA

    def __post_init__(self):
        self.x, self.sim, self.err, self.theory = (np.asarray(a, dtype=np.float64)
                                                   for a in (self.x, self.sim, self.err, self.theory))

    @property
    def pulls(self) -> np.ndarray:
        """(sim - theory)/err per point (0 where both the difference and the error vanish)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            p = (self.sim - self.theory) / self.err
        p[(self.err == 0) & (np.abs(self.sim - self.theory) <= self.tolerance())] = 0.0
        return p

    def tolerance(self) -> np.ndarray:
        """allow + rounding·max|theory| per point (same units as ``sim``)."""
        scale = float(np.nanmax(np.abs(self.theory))) if np.isfinite(self.theory).any() else 0.0
        return np.broadcast_to(np.asarray(self.allow, np.float64) + self.rounding * scale, self.sim.shape)

    def points(self) -> np.ndarray:
        """The points in the verdict: finite theory, error bar and tolerance, and in ``mask``."""
        keep = np.isfinite(self.theory) & np.isfinite(self.err) & np.isfinite(self.tolerance())
        return keep if self.mask is None else keep & np.asarray(self.mask, bool)

    def excess(self) -> np.ndarray:
        """Per compared point: (|sim - theory| - allow - rounding)/err, floored at 0 (inf where a
        zero error bar meets a difference beyond the allowance, or the simulation is not finite)."""
        m = self.points()
        d = np.abs(self.sim - self.theory)[m]
        over = np.maximum(d - self.tolerance()[m], 0.0)
        e = self.err[m]
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(e > 0, over / np.where(e > 0, e, 1.0), np.where(over > 0, np.inf, 0.0))
        return np.where(np.isfinite(d), out, np.inf)

    def verdict(self) -> Verdict:
        ex = self.excess()
        n = ex.size
        if n == 0:
            return Verdict(None, np.nan, np.nan, 0, "no points with a theory value and an error bar")
        deterministic = not (self.err[self.points()] > 0).any()     # a disorder-free run: no error bars
        if self.dof is not None and self.dof < MIN_DOF and not deterministic:
            return Verdict(None, float(ex.max()), np.nan, n,
                           f"error bar from {self.dof + 1} samples (< {MIN_DOF + 1}): rerun with more realisations")
        z = threshold(n, self.dof, self.alpha)
        worst = float(ex.max())
        return Verdict(bool(worst <= z), worst, z, n)

    def summary(self) -> str:
        v = self.verdict()
        kind = "exact" if self.exact else "asymptotic"
        p = self.pulls[self.points()]
        p = p[np.isfinite(p)]
        head = f"{v.word:4s} {self.name:34s} {kind:10s} n={v.points:4d}"
        if v.passed is None:
            return f"{head}  not checked: {v.reason}   ({self.label})"
        dof = "normal" if self.dof is None else f"t{self.dof}"
        raw = f"max|pull| {np.abs(p).max():6.2f}" if p.size else "max|pull|    n/a"
        allow = f", allowance: {self.allow_source}" if self.allow_source else ""
        return (f"{head}  {raw}  excess {v.worst:6.2f} <= {v.z:4.2f} ({dof})" if v.passed else
                f"{head}  {raw}  excess {v.worst:6.2f} >  {v.z:4.2f} ({dof})") + f"   ({self.label}{allow})"


def threshold(n: int, dof: int | None, alpha: float = ALPHA) -> float:
    """Two-sided Bonferroni quantile: P(max over n points of |T| > z) <= alpha for any correlation."""
    q = 1.0 - alpha / (2.0 * n)
    return float(stats.norm.ppf(q) if dof is None else stats.t.ppf(q, dof))


def rounding_allowance(plan) -> float:
    """(N + 2)·ε·√H, relative to max|theory| (N legs, ε of the run's precision, H rows)."""
    eps = float(np.finfo(np.dtype(str(plan.precision))).eps)
    return (getattr(plan, "legs", 3) + 2) * eps * float(np.sqrt(plan.height))


def moments_dof(ds, key: str) -> int | None:
    """Degrees of freedom of the ``{key}_sem`` of a per-realisation observable: its count - 1."""
    n = ds[f"{key}_n"].values
    return int(np.min(n)) - 1 if n.size else None


def reference_state(kernel) -> dict:
    """The merged statistics of a disorder-free ``kernel`` (a NumPy reference kernel; two identical
    realisations, since a batch of one with a uniform overload trips a read-only top row in
    :meth:`ReferenceKernel.loaded_top`): the theory of an averaged equation when the kernel's plan
    holds the mean coefficients (Itô: every model draws a row's disorder independently of the
    forces it acts on, so the mean forces obey the lattice of the mean coefficients exactly)."""
    from grainstress.observables.moments import MergeTree

    tree = MergeTree()
    tree.push(kernel.run_batch(0, 2).granules, 1)
    return tree.result()


def conservation_profile(ds, plan) -> list[Comparison]:
    """<w>(d) = ``plan.nominal_means`` (d·w_g + mean overload), for a model whose row total is
    conserved (periodic sides; the model decides when it applies).  <w>(d) then differs from it
    only by the mean over the realisations of the top row's random overload, A0·ξ per column with
    ξ independent of unit variance (``load.overload``): its standard error A0/√(W·R) is exact, the
    same at every depth, and zero without a random overload."""
    if "profile_mean" not in ds:
        return []
    d = ds.depth.values
    ov = plan.overload
    sites = float(ds.profile_n.values[0])                 # W·R: the top row's columns, all realisations
    err = np.full(d.shape, ov.value / np.sqrt(sites) if ov.random else 0.0)
    return [Comparison("profile <w>(d)", "weight conservation: d·w_g + mean overload", d, "depth",
                       ds.profile_mean.values, err, np.asarray(plan.nominal_means), exact=True,
                       err_source="the random overload's known variance (the row total is conserved)")]
