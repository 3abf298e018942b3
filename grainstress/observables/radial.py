"""Radial bins of 2+1-D layers: where each grain of a row, and each lag vector, falls in r.

Shared by every 2+1-D model and backend (the bins are computed here, on the host, in float64,
and handed to the kernels as integer tables, so all backends bin alike).

Coordinates (:mod:`grainstress.formulae.lattice3d`): grain (i, j) of row t sits at the axial
position (i + s_t, j + s_t); relative to the source grain (i_s, j_s) of row 0 its axial
displacement is (a, b) = (i + s_t - i_s, j + s_t - j_s), each wrapped into [-W/2, W/2) with
periodic sides (the nearest image along each axis of the layer: exact while the response stays
within W/2 of the source, the regime where a periodic silo stands for an infinite one), and its
horizontal position is x = a + c·b, y = s·b (square: c = 0, s = 1; triangular: c = 1/2, s = √3/2),
in in-layer spacings.

Radial bins are the unit annuli k <= r < k + 1 (bin k = floor(r), its coordinate k the inner
radius), bins 0..n-1; points with r >= n fall in no bin (-1).  No annulus is empty on either
lattice (the grains of a layer, or the lag vectors, are 1 apart), whatever the row's shift: bin 0
holds the source grain (shift 0) or its nearest neighbours (0.58 or 0.71 away on shifted rows).

* the response G(x, y, t) is averaged over the grains of each bin of row t, n = W // 2 bins
  (r < W/2: inside the wrapped layer; the triangular layer's rhombus cuts the annuli beyond
  r = (√3/4)·W, which then average over the grains the layer has);
* the connected correlation is averaged over the lag vectors Δ = (Δi, Δj) of each bin of |Δ|,
  n = max_lag + 1 bins, taking one of each pair ±Δ: Δj > 0, or Δj = 0 and Δi >= 0 (a(Δ) = a(-Δ)
  for every realisation, periodic or open, since both are the same pairs of grains).
"""
from __future__ import annotations

import numpy as np

from grainstress.formulae import lattice3d, observe
from grainstress.formulae.bind import bind_modules

_L = bind_modules([lattice3d, observe], {"real": np.float64, "select": np.where, "floor_int": np.floor,
                                          "minimum": np.minimum})


def centred_axial(width: int, shift: float, source: int, periodic: bool) -> np.ndarray:
    """(width,) axial displacements i + shift - source of the grains of one axis, wrapped with periodic
    sides (:func:`grainstress.formulae.observe.centred_x`, the 2D centroid's own formula)."""
    return np.asarray(_L.centred_x(np.arange(width), shift, source, width, periodic), dtype=np.float64)


def layer_xy(lattice: str, width: int, t: int, source: tuple[int, int], periodic: bool,
             shift: float | None = None):
    """``(X, Y)``: the horizontal position of every grain of row t relative to the source, each of
    shape (width (y), width (x)), in in-layer spacings (float64).  ``shift``: the row's axial shift
    s_t, by default the lattice's own stacking (:func:`grainstress.formulae.lattice3d.layer_shift`);
    0 for layers stacked simply, each grain right above one below (the 2+1-D tensorial model)."""
    code = lattice3d.LATTICE_CODES[lattice]
    s = float(_L.layer_shift(code, t)) if shift is None else float(shift)
    a = centred_axial(width, s, source[0], periodic)[None, :]
    b = centred_axial(width, s, source[1], periodic)[:, None]
    X = np.broadcast_to(_L.physical_x(a, b, code), (width, width)).astype(np.float64)
    Y = np.broadcast_to(_L.physical_y(a, b, code), (width, width)).astype(np.float64)
    return X, Y


def radial_bin(r: np.ndarray, n_bins: int) -> np.ndarray:
    """Bin index floor(r) of every distance, -1 beyond the last bin (r >= n_bins)."""
    k = np.floor(np.asarray(r, np.float64)).astype(np.int64)
    return np.where(k < n_bins, k, -1)


def response_bins(lattice: str, width: int, t: int, source: tuple[int, int], periodic: bool,
                  shift: float | None = None) -> np.ndarray:
    """(width, width) int64: the radial bin of every grain of row t around the source (width // 2 bins);
    ``shift`` as in :func:`layer_xy`."""
    X, Y = layer_xy(lattice, width, t, source, periodic, shift)
    return radial_bin(np.hypot(X, Y), width // 2)


def lag_vectors(lattice: str, max_lag: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(di, dj, bin)``: the lag vectors of one half of the disc |Δ| < max_lag + 1 (axial index
    offsets) and their radial bins, ordered by bin, then dj, then di (the order of every sum over them)."""
    code = lattice3d.LATTICE_CODES[lattice]
    rng = np.arange(-max_lag - 1, max_lag + 2)
    di, dj = np.meshgrid(rng, rng, indexing="xy")
    di, dj = di.ravel(), dj.ravel()
    half = (dj > 0) | ((dj == 0) & (di >= 0))
    r = np.hypot(_L.physical_x(di.astype(np.float64), dj.astype(np.float64), code),
                 _L.physical_y(di.astype(np.float64), dj.astype(np.float64), code))
    k = radial_bin(r, max_lag + 1)
    keep = half & (k >= 0)
    di, dj, k = di[keep], dj[keep], k[keep]
    order = np.lexsort((di, dj, k))
    return di[order].astype(np.int64), dj[order].astype(np.int64), k[order].astype(np.int64)


def bin_counts(bins: np.ndarray, n_bins: int) -> np.ndarray:
    """(n_bins,) the number of entries of ``bins`` in each bin (entries -1 ignored)."""
    b = np.asarray(bins).ravel()
    return np.bincount(b[b >= 0], minlength=n_bins)[:n_bins]


def radial_mean(values: np.ndarray, bins: np.ndarray, n_bins: int) -> np.ndarray:
    """Per leading index, the mean of ``values`` over the entries of each bin: values (B, *bins.shape)
    -> (B, n_bins), summed in the order of the flattened entries."""
    B = values.shape[0]
    flat = np.asarray(bins).ravel()
    v = np.asarray(values, np.float64).reshape(B, -1)[:, flat >= 0]
    k = flat[flat >= 0]
    idx = (k[None, :] + n_bins * np.arange(B)[:, None]).ravel()
    sums = np.bincount(idx, weights=v.ravel(), minlength=B * n_bins).reshape(B, n_bins)
    return sums / bin_counts(flat, n_bins)[None, :]
