"""The far tail of bounded q: the local exponent β_loc(u) of S(u) = P(U > u) in the q-model, extrapolated
in depth and set beside the mean-field fixed point.

Section 2.1 (after eq. ``recu``): with every transmission coefficient q <= q_max < 1 the weight
distribution has a tail faster than exponential, ln P(w) ~ -w^β with β = ln N / ln(N q_max)
(:func:`grainstress.theory.beta_tail`; 1.47 for q_max = 0.8, N = 2).  It is a large-w statement: the
local exponent β_loc(u) = d ln(-ln S) / d ln u, u = w/<w>_d (dimensionless), approaches β only as
1/ln S (:mod:`grainstress.observables.tail_slope`), so the asymptote shows only where S is very small.

Shared by ``grainstress report`` (figure ``tail``), ``benchmarks/far_tail.py`` and the validation test:

* :func:`simulate`: one case (N legs, q_max; the scene's ``model.q = {family = "bounded", q_max}``) on a
  periodic silo, float32, the histogram of u at depths d/4, d/2, d (:func:`hist_depths`) in bins of
  1/64 on [0, 8); the run's fixed batches are pooled into ``groups`` independent sub-ensembles, whose
  delete-one jackknife gives every error bar (the sites of one silo share the q's above them, so
  counts pooled over those sites would understate the error);
* :func:`analyse`: β_loc on windows of 0.1 in ln u from u = 1.25 at each depth, and extrapolated in
  depth by :func:`extrapolate`: the distribution of u approaches its d -> ∞ limit with a bias ∝ 1/√d
  (the uniform top row's zero variance decays diffusively), so β_∞ is the intercept of the
  least-squares line β_loc(d) = β_∞ + b/√d through the three depths (refitted in every leave-one-out
  sample), with the parabola in 1/√d (adding c/d) as its systematic check;
* :func:`mean_field`: S(u) and β_loc of the mean-field fixed point of eq. ``recu`` for the same q law
  (:func:`bounded_q_law`; :func:`grainstress.theory.meanfield.mean_field_fixed_point`, direct
  convolution, accurate to S ~ 1e-300), deterministic, on the same windows and far beyond them.

:data:`SIZES`: ``ci`` (N = 2, q_max = 0.8, 2^21 sites at depth 256), ``cpu`` (the four :data:`CASES`,
2^24 sites) and ``gpu`` (the four cases, 1.02e10 sites at depth 256 for N = 2 and 128 for N = 3: the
finite-depth bias coefficient of N = 3 is about half N = 2's).  Width 64 columns: at these depths the
tail does not depend on the width.  Depths in rows; u, S and β dimensionless.
"""
from __future__ import annotations

import time

import numpy as np

from grainstress.observables.tail_slope import jackknife_error, jackknife_slopes, local_slopes, log_windows

__all__ = ["U_MAX", "BINS", "WINDOW", "U_LO", "MIN_SITES", "CASES", "SIZES", "bounded_q_law", "hist_depths",
           "scene_dict", "simulate", "mean_field", "mf_counts", "extrapolate", "analyse", "measure"]

U_MAX, BINS = 8.0, 512              # bins of 1/64 in u
WINDOW = 0.1                        # windows of 0.1 in ln u
U_LO = 1.25                         # the first window's lower edge
MIN_SITES = 100                     # a window is shown when at least this many pooled sites lie beyond it
CASES = ((2, 0.8), (2, 0.7), (3, 0.8), (3, 0.7))

# depth by N: the finite-depth bias of u's distribution falls as c_N/√d with c_3 ≈ c_2/2
# (tests/validation/test_exptail_gamma_law.py), so N = 3 at half the depth has about N = 2's bias
SIZES = {
    "ci": dict(cases=((2, 0.8),), width=64, depth={2: 256, 3: 128}, batch=2048, batches=16, groups=16),
    "cpu": dict(cases=CASES, width=64, depth={2: 256, 3: 128}, batch=16384, batches=16, groups=16),
    "gpu": dict(cases=CASES, width=64, depth={2: 256, 3: 128}, batch=1 << 19, batches=304, groups=16),
}


def bounded_q_law(N: int, q_max: float):
    """The law of one incoming q of the ``bounded`` family (a frozen scipy.stats distribution)."""
    from scipy import stats

    lam = (q_max - 1.0 / N) / (1.0 - 1.0 / N)
    return stats.beta(1, N - 1, loc=(1.0 - lam) / N, scale=lam)


def hist_depths(depth: int) -> list[int]:
    """The histogram depths of a silo ``depth`` rows deep: depth/4, depth/2 and depth (the finite-depth
    extrapolation's three points)."""
    return sorted({max(1, depth >> k) for k in (2, 1, 0)})


def scene_dict(N: int, q_max: float, width: int, depth: int, realisations: int, batch: int,
               backend: str = "auto", seed: int = 17, depths=None) -> dict:
    """The scene of one case: the q-model with ``legs = N`` and bounded q on a periodic silo ``width`` x
    ``depth``, float32, the histogram of u at ``depths`` (default :func:`hist_depths`) in :data:`BINS` bins
    on [0, :data:`U_MAX`)."""
    return {"name": f"far-tail-N{N}-q{q_max:g}",
            "silo": {"width": width, "height": depth},
            "model": {"kind": "q", "legs": N, "q": {"family": "bounded", "q_max": q_max}},
            "ensemble": {"realisations": realisations, "seed": seed, "batch": batch},
            "observe": {"depths": list(depths or hist_depths(depth)), "histogram": {"bins": BINS, "u_max": U_MAX},
                        "profile": False},
            "run": {"backend": backend, "precision": "float32"}}


def simulate(N: int, q_max: float, width: int, depth: int, batch: int, batches: int, groups: int,
             backend: str = "auto", seed: int = 17, depths=None, warmup: bool = True) -> dict:
    """Run one case; return its per-group counts (groups, depths, BINS + 2), wall times and cost.
    ``warmup``: first run 64 realisations, so that ``wall_s`` leaves out compiling the kernels (timed
    as ``warmup_s``)."""
    from grainstress.runners.ensemble import run
    from grainstress.scene import Scene

    if batches % groups:
        raise ValueError(f"batches ({batches}) must be a multiple of groups ({groups})")
    R = batch * batches
    scene = Scene.from_dict(scene_dict(N, q_max, width, depth, R, batch, backend, seed, depths))
    t0 = time.perf_counter()     # warm-up: compiles (or loads) the kernels, cached on the plan's spec
    if warmup:
        run(scene.replace(**{"ensemble.realisations": 64, "ensemble.batch": 64}), progress=False)
    warm = time.perf_counter() - t0
    per_group = R // groups
    snaps = []

    def take(res):
        if res.completed % per_group == 0:
            snaps.append(np.asarray(res.state["hist_counts"], dtype=np.int64).copy())

    t0 = time.perf_counter()
    res = run(scene, on_batch=take, progress=False)
    wall = time.perf_counter() - t0
    if len(snaps) != groups:                 # pragma: no cover - fixed batches end every group exactly
        raise RuntimeError(f"{len(snaps)} group snapshots, expected {groups}")
    cum = np.stack(snaps)
    counts = np.diff(np.concatenate([np.zeros_like(cum[:1]), cum]), axis=0)
    prov = res.provenance
    return {"N": N, "q_max": q_max, "width": width, "depth": depth, "depths": list(res.plan.hist_depths),
            "realisations": R, "batch": batch, "groups": groups, "sites_per_depth": R * width,
            "site_updates": int(prov.get("site_updates", R * width * depth)), "wall_s": wall,
            "run_loop_s": float(prov.get("wall_time_s", wall)), "warmup_s": warm,
            "backend": prov.get("backend"), "device": prov.get("device"), "scheme": prov.get("kernel_scheme"),
            "precision": "float32", "seed": seed, "counts": counts.tolist()}


def mean_field(N: int, q_max: float, u_max: float = 16.0, per_bin: int = 4) -> dict:
    """S(u) of the mean-field fixed point on a grid of ``per_bin`` nodes per histogram bin (du = 1/256 to
    u = 16), S(u_j) = the node masses above u_j plus half of u_j's own (the mass of node j spread over
    [u_j - du/2, u_j + du/2)), summed from the far end so that S keeps its relative accuracy down to
    ~1e-300; its β_loc curve (central differences of ln(-ln S) in ln u) and S at the histogram edges."""
    from grainstress.theory.meanfield import mean_field_fixed_point

    du = U_MAX / BINS / per_bin
    n_u = int(round(u_max / du)) + 1
    u, p, it = mean_field_fixed_point(bounded_q_law(N, q_max), N=N, u_max=u_max, n_u=n_u, conv="direct")
    mass = p * du
    mass[0] /= 2.0
    mass /= mass.sum()
    S = np.cumsum(mass[::-1])[::-1] - 0.5 * mass
    ok = (S > 1e-280) & (S < 0.5) & (u > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.gradient(np.log(-np.log(S)), np.log(np.maximum(u, du)))
    edges = np.minimum(np.arange(BINS + 1) * per_bin, u.size - 1)
    return {"u": u[ok], "S": S[ok], "beta_loc": slope[ok], "iterations": int(it), "du": du,
            "S_edges": np.concatenate([[1.0], S[edges[1:]]])}


def mf_counts(mf: dict) -> np.ndarray:
    """The mean field's probabilities in the benchmark's bins, in the ``hist_counts`` layout."""
    Se = mf["S_edges"]
    return np.concatenate([[0.0], np.clip(-np.diff(Se), 0.0, None), [Se[-1]]])


def extrapolate(depths, betas, order: int = 1) -> np.ndarray:
    """β_loc(d -> ∞): the intercept of the least-squares polynomial of degree ``order`` in 1/√d through
    β_loc at the depths (order 1: β_∞ + b/√d, the leading finite-depth correction; order 2 adds c/d, exact
    through three depths); ``betas`` (..., n_depths, n_w) -> (..., n_w)."""
    x = 1.0 / np.sqrt(np.asarray(depths, dtype=np.float64))
    w = np.linalg.pinv(np.vander(x, order + 1, increasing=True))[0]     # the intercept's weights
    return np.einsum("d,...dw->...w", w, np.asarray(betas, dtype=np.float64))


def analyse(case: dict, mf: dict | None) -> dict:
    """β_loc(u) on the windows at each depth (survival and density) and extrapolated to d -> ∞, with
    delete-one-group jackknife errors (the extrapolation refitted in every leave-one-out sample)."""
    from grainstress.theory import beta_tail

    win = log_windows(U_LO, U_MAX, WINDOW)
    counts = np.asarray(case["counts"])           # (groups, depths, bins + 2)
    depths = case["depths"]
    out = {"windows": win.tolist(), "beta": beta_tail(case["N"], case["q_max"]), "depth": {}}
    tabs = {}
    for kind in ("survival", "density"):
        tabs[kind] = [jackknife_slopes(counts[:, j], U_MAX, win, kind) for j in range(len(depths))]
    for j, d in enumerate(depths):
        s, p = tabs["survival"][j], tabs["density"][j]
        out["depth"][str(d)] = {"beta_S": s.beta, "err_S": s.err, "beta_P": p.beta, "err_P": p.err,
                                "tail_sites": s.tail_sites, "S_hi": s.S_hi, "usable": s.usable(MIN_SITES)}
    for kind, key in (("survival", "S"), ("density", "P")):
        t = tabs[kind]
        for order, name in ((1, "inf"), (2, "inf2")):
            if order >= len(depths):
                continue
            out[f"{name}_{key}"] = extrapolate(depths, np.stack([x.beta for x in t]), order)
            loo = extrapolate(depths, np.stack([x.loo for x in t], axis=1), order)     # (groups, n_w)
            out[f"{name}_err_{key}"] = jackknife_error(loo)
    out["inf_usable"] = np.all([out["depth"][str(d)]["usable"] for d in depths], axis=0)
    if mf is not None:
        c = mf_counts(mf)
        out["mf_S"] = local_slopes(c, U_MAX, win, "survival")
        out["mf_P"] = local_slopes(c, U_MAX, win, "density")
    return out


def measure(N: int, q_max: float, size: str = "ci", backend: str = "auto", warmup: bool = False) -> dict:
    """One case at ``size``'s silo and ensemble (:data:`SIZES`): :func:`simulate`, then :func:`analyse`
    beside the :func:`mean_field`; the case returned holds ``analysis`` and the mean field's arrays in
    ``mean_field`` (``u``, ``S``, ``beta_loc``, ``iterations``, ``du``)."""
    cfg = SIZES[size]
    c = simulate(N, q_max, cfg["width"], cfg["depth"][N], cfg["batch"], cfg["batches"], cfg["groups"], backend,
                 warmup=warmup)
    mf = mean_field(N, q_max)
    c["analysis"] = analyse(c, mf)
    c["mean_field"] = {k: mf[k] for k in ("u", "S", "beta_loc", "iterations", "du")}
    return c
