"""Observables of 2+1-D layers accumulated while rows stream (NumPy reference, every 2+1-D model).

A row is a layer w of shape (batch, W (y), W (x)); the plan is any 2+1-D plan (it has
``lattice``, ``response_source`` and ``response_source_y`` besides the fields every plan has).
Every reduction is per granule (:mod:`grainstress.observables.granules`), and only the
observables the plan asks for do any work.  Keys and dims: :mod:`grainstress.observables.layout`.

* ``profile``: moments of w over the W² sites and the realisations of a granule, per depth;
* ``hist_counts``/``hist_u``: counts of u = w/<w>_d in fixed bins, and moments of u (as in 2D);
* ``centroid_xy`` (depth, axis): moments over realisations of the centroid ([x], [y])(t) =
  Σ g·(x, y) of the response g, (x, y) the horizontal position about the source
  (:func:`grainstress.observables.radial.layer_xy`); ``centroid_r2``: of [x]² + [y]² (its mean is
  the centroid wandering <[r]²>(t));
* ``response_xy`` (response depth, y, x): moments over realisations of g at the response depths;
  ``response_radial`` (response depth, radius): of the mean of g over each unit annulus about
  the source (:mod:`grainstress.observables.radial`), one value per realisation;
* ``corr_radial`` (corr depth, corr radius): moments over realisations of c(r) = the mean over
  the lag vectors Δ of annulus r of a(Δ) = mean_i δw_i·δw_{i+Δ} (δw = w - <w>_d; circular with
  periodic sides, the pairs inside the layer with open ones), and ``corr_mean`` of mean_i δw_i,
  so that C(r, t) = <c(r)> - <δw>².

Single realisations: ``samples`` hold g at the response depths, (response depth, W, W).
"""
from __future__ import annotations

import numpy as np

from grainstress.formulae.lattice3d import ROW_PERIOD
from grainstress.observables import radial
from grainstress.observables.granules import granule_counts, granule_moments, n_granules
from grainstress.observables.moments import Moments
from grainstress.backends.numpy.prims import namespace
from grainstress.formulae import observe
from grainstress.formulae.bind import bind_modules

_O = bind_modules([observe], namespace("float64"))


class LayerObservers:
    """The observers of one batch [r0, r1) of a 2+1-D plan: call :meth:`row` for every row."""

    def __init__(self, plan, r0: int, r1: int):
        self.p = plan
        self.r0, self.r1 = r0, r1
        self.nG = n_granules(r1 - r0)
        self.rows: dict[str, list] = {}
        p, W = plan, plan.width
        self.source = (p.response_source, p.response_source_y)
        self.samples = {r: np.zeros((len(p.response_depths), W, W))
                        for r in range(r0, min(r1, p.response_samples))} if p.response else {}
        if p.corr_depths:
            self.lags = radial.lag_vectors(p.lattice, p.corr_max_lag)
        self._xy: dict[int, tuple] = {}
        # rows stacked otherwise than the lattice's own close packing give their shift (and period)
        self.shift = getattr(plan, "layer_shift", lambda t: None)
        self.period = getattr(plan, "row_period", ROW_PERIOD[plan.lattice])

    def _add(self, key, value):
        self.rows.setdefault(key, []).append(value)

    def xy(self, t: int):
        """(X, Y) of row t about the source (cached per row class of the lattice)."""
        c = t % self.period
        if c not in self._xy:
            self._xy[c] = radial.layer_xy(self.p.lattice, self.p.width, t, self.source, self.p.periodic,
                                          self.shift(t))
        return self._xy[c]

    def row(self, t: int, w: np.ndarray, g: np.ndarray | None):
        """Observe row t (depth t + 1): w (and the response g) of shape (batch, W, W)."""
        p, d = self.p, t + 1
        w64 = w.astype(np.float64)
        if p.profile:
            self._add("profile", granule_moments(w64, site_axes=(1, 2)))
        if d in p.hist_depths:
            self._histogram(w64.reshape(w64.shape[0], -1) / p.nominal_means[t])
        if d in p.corr_depths:
            self._correlation(w64 - p.nominal_means[t])
        if g is not None:
            self._response(t, g.astype(np.float64))

    def _histogram(self, u: np.ndarray):
        p = self.p
        b = _O.hist_bin(u, p.hist_bins / p.hist_umax, p.hist_bins) + 1      # 0 = under, bins + 1 = over
        B, nb = u.shape[0], p.hist_bins + 2
        counts = np.bincount((b + nb * np.arange(B)[:, None]).ravel(), minlength=B * nb).reshape(B, nb)
        self._add("hist_counts", granule_counts(counts))
        self._add("hist_u", granule_moments(u, site_axes=(1,)))

    def _response(self, t: int, g: np.ndarray):
        p, d = self.p, t + 1
        X, Y = self.xy(t)
        c = np.stack([(g * X).sum(axis=(1, 2)), (g * Y).sum(axis=(1, 2))], axis=1)     # (B, 2)
        self._add("centroid_xy", granule_moments(c))
        self._add("centroid_r2", granule_moments(c[:, 0] * c[:, 0] + c[:, 1] * c[:, 1]))
        if d in p.response_depths:
            j = p.response_depths.index(d)
            self._add("response_xy", granule_moments(g))
            bins = radial.response_bins(p.lattice, p.width, t, self.source, p.periodic, self.shift(t))
            self._add("response_radial", granule_moments(radial.radial_mean(g, bins, p.width // 2)))
            for r, s in self.samples.items():
                s[j] = g[r - self.r0]

    def _correlation(self, dw: np.ndarray):
        p = self.p
        W = p.width
        di, dj, k = self.lags
        a = np.empty((dw.shape[0], len(di)))
        for n, (x, y) in enumerate(zip(di, dj)):
            if p.periodic:
                a[:, n] = (dw * np.roll(dw, (-y, -x), axis=(1, 2))).mean(axis=(1, 2))
            else:
                ys, xs = slice(max(0, -y), W - max(0, y)), slice(max(0, -x), W - max(0, x))
                ys2, xs2 = slice(max(0, y), W - max(0, -y)), slice(max(0, x), W - max(0, -x))
                a[:, n] = (dw[:, ys, xs] * dw[:, ys2, xs2]).mean(axis=(1, 2))
        self._add("corr_radial", granule_moments(radial.radial_mean(a, k, p.corr_max_lag + 1)))
        self._add("corr_mean", granule_moments(dw.mean(axis=(1, 2))))

    def granules(self) -> list[dict]:
        """Per-granule summaries: each key's rows stacked (the depth becomes axis 1), cut by granule."""
        stacked = {}
        for key, vals in self.rows.items():
            if key == "hist_counts":
                stacked[key] = np.stack(vals, axis=1)
            else:
                stacked[key] = Moments(np.stack([v.n for v in vals], 1), np.stack([v.mean for v in vals], 1),
                                       np.stack([v.m2 for v in vals], 1))
        return [{k: (v[i] if isinstance(v, np.ndarray) else Moments(v.n[i], v.mean[i], v.m2[i]))
                 for k, v in stacked.items()} for i in range(self.nG)]
