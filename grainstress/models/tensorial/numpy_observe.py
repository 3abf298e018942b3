"""Observables of the tensorial models (NumPy reference), on top of the q-model's.

The q-model observers (:class:`RowObservers`) see σzz = F_t as their weight w
and g_t as the response: ``profile``, ``hist_counts``/``hist_u`` (σzz/<σzz>_d;
the fraction of negative σzz is the under-flow count over the total),
``response``, ``centroid``, ``corr`` (C(x,t) of σzz), ``outflow`` (of F_t)
keep their meaning.  Added per granule (see
:mod:`grainstress.observables.layout`):

* ``profile_shear``: moments of F_x over sites and realisations per depth;
* ``hist_sxz``: per realisation, the fraction of its sites in each bin of
  v = σxz/<σzz>_d on [-u_max, u_max) (under, bins..., over): its mean over
  realisations is the histogram, with an ensemble error bar per bin;
  ``hist_sxz_u``: moments of v over sites and realisations;
* ``response_shear``: moments over realisations of g_x(x) (R_s, eq. ``R'``);
* ``peak_mass``/``peak_x``/``peak_var`` (depth, half): per realisation and
  half h (x < 0, x > 0), m_h = Σ w_h g_t, X_h = Σ w_h x g_t / m_h and
  V_h = Σ w_h (x - X_h)² g_t / m_h; ``peak_sep``: X_+ - X_- per realisation;
* ``outflow_shear``: F_x leaving through the open sides.
"""
from __future__ import annotations

import numpy as np

from grainstress.formulae import observe
from grainstress.models.tensorial.formulae import observe as observe_tensorial
from grainstress.formulae.bind import bind_modules
from grainstress.observables.granules import granule_moments
from grainstress.backends.numpy.observe import RowObservers
from grainstress.backends.numpy.prims import namespace

_O = bind_modules([observe, observe_tensorial], namespace("float64"))


class TensorObservers(RowObservers):
    def __init__(self, plan, r0: int, r1: int):
        super().__init__(plan, r0, r1)
        p = plan
        x = _O.centred_x(self.cols, 0.0, p.response_source, p.width, p.periodic)
        self.x = np.asarray(x, np.float64)
        self.halves = np.stack([_O.half_weight(self.x, -1), _O.half_weight(self.x, 1)])   # (2, W)

    def row_tensor(self, t: int, f, g):
        """Observe row t: f = (F_t, F_x) of the loaded channel, g = (g_t, g_x) or None."""
        p, d = self.p, t + 1
        self.row(t, f[0], None if g is None else g[0])
        fx = f[1].astype(np.float64)
        if p.profile:
            self._add("profile_shear", granule_moments(fx, site_axes=(1,)))
        if d in p.hist_depths:
            self._sxz_histogram(fx / p.nominal_means[t])
        if g is not None:
            gt = g[0].astype(np.float64)
            self._peaks(gt)
            if d in p.response_depths:
                self._add("response_shear", granule_moments(g[1].astype(np.float64)))

    def _sxz_histogram(self, v: np.ndarray):
        p = self.p
        nb = p.hist_bins
        b = _O.sxz_bin(v, p.hist_umax, nb / (2.0 * p.hist_umax), nb) + 1        # 0 = under, nb + 1 = over
        B, W = v.shape
        flat = (b + (nb + 2) * np.arange(B)[:, None]).ravel()
        frac = np.bincount(flat, minlength=B * (nb + 2)).reshape(B, nb + 2) / W
        self._add("hist_sxz", granule_moments(frac))
        self._add("hist_sxz_u", granule_moments(v, site_axes=(1,)))

    def _peaks(self, g: np.ndarray):
        wg = g[:, None, :] * self.halves[None]                                    # (B, 2, W)
        with np.errstate(invalid="ignore", divide="ignore"):
            m = wg.sum(axis=2)
            X = (wg * self.x).sum(axis=2) / m
            dx = self.x[None, None, :] - X[:, :, None]
            V = (wg * dx * dx).sum(axis=2) / m
        self._add("peak_mass", granule_moments(m))
        self._add("peak_x", granule_moments(X))
        self._add("peak_var", granule_moments(V))
        self._add("peak_sep", granule_moments(X[:, 1] - X[:, 0]))

    def outflow_tensor(self, t: int, lost):
        if self.p.outflow:
            self._add("outflow", granule_moments(lost[0]))
            self._add("outflow_shear", granule_moments(lost[1]))
