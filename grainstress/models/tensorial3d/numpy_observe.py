"""Observables of the 2+1-D tensorial model (NumPy), on top of the shared layer observers.

:class:`grainstress.backends.numpy.observe_layers.LayerObservers` sees σzz = F_t as its weight w
and g_t as the response: ``profile``, ``hist_counts``/``hist_u`` (σzz/<σzz>_d; the fraction of
negative σzz is the under-flow count over the total), ``response_xy``/``response_radial``,
``centroid_xy``/``centroid_r2`` and ``corr_radial`` (C(r, t) of σzz) keep their meaning.  Added
per granule (keys and dims: :mod:`grainstress.observables.layout`):

* ``profile_shear_xy`` (depth, axis): moments of F_x and F_y over the sites and realisations;
* ``response_r2`` (depth): per realisation S(t) = Σ_sites |r|²·g_t, r the horizontal position
  about the source (:func:`grainstress.observables.radial.layer_xy`, rows unshifted): its mean
  is exactly (1 - p̄)·t² for the three-leg model, the ring's 2(c0 t/tan ψ)²;
* ``response_shear_radial`` (response depth, radius): per realisation, the mean over each unit
  annulus of the radial component g_r = (g_x·x + g_y·y)/|r| of the horizontal response (0 at r = 0).

With periodic sides a(Δ) of ``corr_radial`` is the circular autocorrelation of the layer by FFT
(Wiener–Khinchin: the same sum as the shared observer's, in another order, W² log W per layer
instead of W² per lag vector).

The compiled backends reduce the observables of every row on the device (per realisation, then
per granule here: :func:`row_granules`) and hand the layers of the observed depths to
:meth:`Tensor3Observers.at_depth`, so that both feed the granules the same formulas.
"""
from __future__ import annotations

import numpy as np

from grainstress.backends.numpy.observe_layers import LayerObservers
from grainstress.observables import radial
from grainstress.observables.granules import granule_counts, granule_moments, n_granules
from grainstress.observables.moments import GRANULE, Moments


class Tensor3Observers(LayerObservers):
    """The observers of one batch [r0, r1) of a :class:`grainstress.models.tensorial3d.plan.T3Plan`."""

    def __init__(self, plan, r0: int, r1: int):
        super().__init__(plan, r0, r1)
        self._geom = None

    def geometry(self):
        """(X, Y, |r|², radial unit components (ux, uy), response bins) of the (unshifted) rows, cached."""
        if self._geom is None:
            p = self.p
            X, Y = self.xy(0)
            R2 = X * X + Y * Y
            R = np.sqrt(R2)
            with np.errstate(invalid="ignore", divide="ignore"):
                ux, uy = np.where(R > 0, X / R, 0.0), np.where(R > 0, Y / R, 0.0)
            self._geom = (X, Y, R2, ux, uy, radial.radial_bin(R, p.width // 2))
        return self._geom

    def row_tensor(self, t: int, f, g):
        """Observe row t: f = (F_t, F_x, F_y) of the loaded channel, g = (g_t, g_x, g_y) or None; (B, W, W) each."""
        p, d = self.p, t + 1
        self.row(t, f[0], None if g is None else g[0])
        if p.profile:
            fh = np.stack([f[1], f[2]], axis=1).astype(np.float64)           # (B, 2, W, W)
            self._add("profile_shear_xy", granule_moments(fh, site_axes=(2, 3)))
        if g is not None:
            R2 = self.geometry()[2]
            self._add("response_r2", granule_moments((g[0].astype(np.float64) * R2).sum(axis=(1, 2))))
            if d in p.response_depths:
                self._shear_radial(g)

    def _shear_radial(self, g):
        p = self.p
        _, _, _, ux, uy, bins = self.geometry()
        gr = g[1].astype(np.float64) * ux + g[2].astype(np.float64) * uy
        self._add("response_shear_radial", granule_moments(radial.radial_mean(gr, bins, p.width // 2)))

    def _correlation(self, dw: np.ndarray):
        if not self.p.periodic:
            return super()._correlation(dw)
        p = self.p
        di, dj, k = self.lags
        F = np.fft.fft2(dw, axes=(1, 2))
        a = np.fft.ifft2(F * np.conj(F), axes=(1, 2)).real / (p.width * p.width)
        self._add("corr_radial", granule_moments(radial.radial_mean(a[:, dj % p.width, di % p.width], k,
                                                                    p.corr_max_lag + 1)))
        self._add("corr_mean", granule_moments(dw.mean(axis=(1, 2))))

    def at_depth(self, t: int, ft: np.ndarray | None, g):
        """The observables of one observed depth from its layers (a compiled backend's copies): the
        correlation of F_t, and the response's G(x, y), radial averages and samples; the histogram's
        counts and moments come from the device (:func:`row_granules`)."""
        p, d = self.p, t + 1
        if d in p.corr_depths:
            self._correlation(ft.astype(np.float64) - p.nominal_means[t])
        if g is not None and d in p.response_depths:
            g64 = g[0].astype(np.float64)
            j = p.response_depths.index(d)
            self._add("response_xy", granule_moments(g64))
            bins = radial.response_bins(p.lattice, p.width, t, self.source, p.periodic, self.shift(t))
            self._add("response_radial", granule_moments(radial.radial_mean(g64, bins, p.width // 2)))
            for r, s in self.samples.items():
                s[j] = g64[r - self.r0]
            self._shear_radial(g)


def pooled(mean: np.ndarray, m2: np.ndarray, sites: int, B: int) -> Moments:
    """Per-granule moments over realisations and sites from per-realisation (mean, M2) over ``sites`` sites
    each: mean (B, ...) -> Moments (G, ...), Chan's merge of equal counts."""
    out_n, out_mean, out_m2 = [], [], []
    for g0 in range(0, B, GRANULE):
        m, q = mean[g0:g0 + GRANULE], m2[g0:g0 + GRANULE]
        mg = m.mean(axis=0)
        out_n.append(np.full(mg.shape, m.shape[0] * sites, np.int64))
        out_mean.append(mg)
        out_m2.append(q.sum(axis=0) + sites * ((m - mg) ** 2).sum(axis=0))
    return Moments(np.stack(out_n), np.stack(out_mean), np.stack(out_m2))


def row_granules(plan, obs: Tensor3Observers, B: int, layer_mean=None, layer_m2=None, resp=None,
                 counts=None) -> list[dict]:
    """The granule summaries of a batch from the device's per-row reductions and ``obs`` (the observed depths).

    ``layer_mean``, ``layer_m2``: (H, B, 3) per-realisation mean and M2 of (F_t, F_x, F_y) over the layer
    (rows without a profile or histogram are ignored); ``resp``: (H, B, 3) per-realisation Σ g_t·(x, y, |r|²);
    ``counts``: (len(hist_depths), B, bins + 2) histogram counts of σzz/<σzz>_d (under, bins, over).
    """
    p, sites = plan, plan.width * plan.width
    out = {}
    if p.profile:
        prof = pooled(layer_mean.transpose(1, 0, 2), layer_m2.transpose(1, 0, 2), sites, B)   # (G, H, 3)
        out["profile"] = Moments(prof.n[..., 0], prof.mean[..., 0], prof.m2[..., 0])
        out["profile_shear_xy"] = Moments(prof.n[..., 1:], prof.mean[..., 1:], prof.m2[..., 1:])
    if p.hist_depths:
        rows = [d - 1 for d in p.hist_depths]
        nom = np.asarray(p.nominal_means, np.float64)[rows][:, None]
        u = pooled((layer_mean[rows, :, 0] / nom).T, (layer_m2[rows, :, 0] / (nom * nom)).T, sites, B)
        out["hist_u"] = u
        out["hist_counts"] = granule_counts(np.asarray(counts).transpose(1, 0, 2))
    if p.response:
        cen = granule_moments(resp.transpose(1, 0, 2))                                         # (G, H, 3)
        out["centroid_xy"] = Moments(cen.n[..., :2], cen.mean[..., :2], cen.m2[..., :2])
        c2 = resp[..., 0] ** 2 + resp[..., 1] ** 2
        out["centroid_r2"] = granule_moments(c2.T)
        out["response_r2"] = Moments(cen.n[..., 2], cen.mean[..., 2], cen.m2[..., 2])
    granules = obs.granules()
    nG = n_granules(B)
    for i in range(nG):
        for key, v in out.items():
            granules[i][key] = v[i] if isinstance(v, np.ndarray) else Moments(v.n[i], v.mean[i], v.m2[i])
    return granules
