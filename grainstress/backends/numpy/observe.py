"""Observables accumulated while rows stream (NumPy reference).

For each row (depth d = t + 1) only the observables the plan asks for do
any work.  Every reduction is per granule (see
:mod:`grainstress.observables.granules`); the definitions are:

* ``profile``: moments of w over the sites and realisations of a granule;
* ``hist``: counts of u = w/<w>_d in fixed bins, plus the moments of u;
* ``response``: moments over realisations of g(x) at the response depths;
* ``centroid``/``centroid2``: moments of [x](t) = Σ_x x·g(x,t) and of [x]²;
* ``corr``: moments of a(x) = mean_i δw_i·δw_{i+x} (δw = w - <w>_d), and
  ``corr_mean`` of mean_i δw_i, so that C(x) = <a(x)> - <δw>²;
* ``outflow``: moments over realisations of the weight leaving left/right,
  per parent depth.
"""
from __future__ import annotations

import numpy as np

from grainstress.formulae import lattice, observe
from grainstress.formulae.bind import bind_modules
from grainstress.observables.granules import granule_counts, granule_moments, n_granules
from grainstress.observables.moments import Moments
from grainstress.backends.contract import MAX_FIELDS
from grainstress.backends.numpy.prims import namespace

_O = bind_modules([observe], namespace("float64"))


class RowObservers:
    def __init__(self, plan, r0: int, r1: int):
        self.p = plan
        self.r0, self.r1 = r0, r1
        self.nG = n_granules(r1 - r0)
        self.rows: dict[str, list] = {}
        self.samples: dict[int, np.ndarray] = {}
        self.fields: dict[int, np.ndarray] = {}
        p = plan
        self.cols = np.arange(p.width)
        if p.response_samples and r0 < p.response_samples:
            for r in range(r0, min(r1, p.response_samples)):
                self.samples[r] = np.zeros((len(p.response_depths), p.width))
        if p.fields:
            for r in range(r0, min(r1, MAX_FIELDS)):
                self.fields[r] = np.zeros((2 if p.response else 1, p.height, p.width))

    def _add(self, key, value):
        self.rows.setdefault(key, []).append(value)

    def row(self, t: int, w: np.ndarray, g: np.ndarray | None):
        p, d = self.p, t + 1
        w64 = w.astype(np.float64)
        if p.profile:
            self._add("profile", granule_moments(w64, site_axes=(1,)))
        if d in p.hist_depths:
            self._histogram(w64 / p.nominal_means[t])
        if d in p.corr_depths:
            self._correlation(w64 - p.nominal_means[t])
        if d in getattr(p, "pressure_depths", ()):   # q-model plans only
            self._add("pressure", granule_moments(w64))
        if p.response:
            g64 = g.astype(np.float64)
            x = _O.centred_x(self.cols, lattice.row_shift(p.legs, t), p.response_source,
                             p.width, p.periodic)
            cx = (g64 * x).sum(axis=1)
            self._add("centroid", granule_moments(cx))
            self._add("centroid2", granule_moments(cx * cx))
            if d in p.response_depths:
                j = p.response_depths.index(d)
                self._add("response", granule_moments(g64))
                for r, s in self.samples.items():
                    s[j] = g64[r - self.r0]
        for r, f in self.fields.items():
            f[0, t] = w64[r - self.r0]
            if p.response:
                f[1, t] = g[r - self.r0]

    def _histogram(self, u: np.ndarray):
        p = self.p
        b = _O.hist_bin(u, p.hist_bins / p.hist_umax, p.hist_bins)      # (B, W) in [-1, bins]
        onehot_idx = b + 1                                                # 0 = under, bins+1 = over
        B, nb = u.shape[0], p.hist_bins + 2
        flat = (onehot_idx + nb * np.arange(B)[:, None]).ravel()
        counts = np.bincount(flat, minlength=B * nb).reshape(B, nb)
        self._add("hist_counts", granule_counts(counts))
        self._add("hist_u", granule_moments(u, site_axes=(1,)))

    def _correlation(self, dw: np.ndarray):
        p = self.p
        W, L = p.width, p.corr_max_lag
        a = np.empty((dw.shape[0], L + 1))
        for x in range(L + 1):
            if p.periodic:
                a[:, x] = (dw * np.roll(dw, -x, axis=1)).mean(axis=1)
            else:
                a[:, x] = (dw[:, :W - x] * dw[:, x:]).mean(axis=1)
        self._add("corr", granule_moments(a))
        self._add("corr_mean", granule_moments(dw.mean(axis=1)))

    def outflow(self, t: int, lost: np.ndarray | None):
        if self.p.outflow:
            self._add("outflow", granule_moments(lost))

    def granules(self) -> list[dict]:
        """Per-granule summaries: stack the rows (depth becomes axis 1) and cut by granule."""
        stacked = {}
        for key, vals in self.rows.items():
            if key == "hist_counts":
                stacked[key] = np.stack(vals, axis=1)
            else:
                stacked[key] = Moments(np.stack([v.n for v in vals], 1), np.stack([v.mean for v in vals], 1),
                                       np.stack([v.m2 for v in vals], 1))
        out = []
        for i in range(self.nG):
            out.append({k: (v[i] if isinstance(v, np.ndarray) else Moments(v.n[i], v.mean[i], v.m2[i]))
                        for k, v in stacked.items()})
        return out
