"""The q-model's closed forms of the theory, compared with a results file.

* ``response``: the averaged response equals the bare lattice kernel G0 (eq. ``Q2``, Itô) for any
  q family with <q_k> = 1/N;
* ``centroid2``: <[x]²>(t) of the exact pair-walk result (:mod:`grainstress.theory.lattice_walks`;
  families with a closed-form E[q_k q_l]);
* ``histogram``: P(u) against the Gamma law of parameter N (eq. ``exptail``, uniform q), asymptotic:
  the finite-depth bias (~1/√d) shows as residuals.
"""
from __future__ import annotations

import numpy as np

from grainstress.compare import Comparison


def comparisons(res) -> list[Comparison]:
    from grainstress.formulae.lattice import leg_offset
    from grainstress.observables.layout import response_x
    from grainstress.theory import pstar_pdf
    from grainstress.theory.lattice_walks import centroid_variance, qq_moments

    ds, scene, plan = res.dataset, res.scene, res.plan
    out: list[Comparison] = []
    N, fam = plan.legs, scene.model.q.family
    if "response_mean" in ds and plan.periodic:
        for dep in ds.response_depth.values:
            g = np.zeros(plan.width)
            g[plan.response_source] = 1.0
            for t in range(int(dep) - 1):       # fixed-q propagation on the same lattice
                g = sum(np.roll(g / N, leg_offset(k, N, t)) for k in range(N))
            x = response_x(plan, int(dep))
            # far tails where G0 < 1e-4 max G0: a handful of realisations carry them, so their
            # standard error is not Gaussian; compare the body of the kernel
            order = np.argsort(x)
            order = order[g[order] > 1e-4 * g.max()]
            out.append(Comparison(f"response G(x, d={dep})", "eq. Q2: <G> = bare lattice G0 (Ito)", x[order],
                                  "x (columns)", ds.response_mean.sel(response_depth=dep).values[order],
                                  ds.response_sem.sel(response_depth=dep).values[order], g[order], exact=True))
    if "centroid2_mean" in ds and plan.periodic and fam in ("uniform", "binary", "fixed"):
        H = plan.height
        out.append(Comparison("centroid <[x]^2>(d)", "pair-walk exact result; -> t^(1/2) (sec. 2.4)",
                              ds.depth.values, "depth", ds.centroid2_mean.values, ds.centroid2_sem.values,
                              centroid_variance(N, qq_moments(fam, N), H), exact=True))
    if "hist_density" in ds and fam == "uniform":
        u = ds.w_bin.values
        du = float(u[1] - u[0]) if u.size > 1 else 1.0
        for dep in ds.hist_depth.values:
            n = ds.hist_counts.sel(hist_depth=dep).values
            total = n.sum() + float(ds.hist_over.sel(hist_depth=dep) + ds.hist_under.sel(hist_depth=dep))
            out.append(Comparison(f"P(u) at d={dep}", f"eq. exptail: Gamma law of parameter N={N}", u,
                                  "u = w/<w>", n / (total * du), np.sqrt(n) / (total * du),
                                  pstar_pdf(u, N), exact=False))
            out[-1].mask = n >= 10
    return out
