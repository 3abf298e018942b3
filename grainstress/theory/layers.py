"""Exact results of the scalar q-model on 2+1-D lattices (:mod:`grainstress.formulae.lattice3d`).

All three follow from two facts of the lattice model: the q's of a grain are independent of
everything above it, and Σ_k <q_k> = 1 with <q_k> = 1/N; only E[q_k q_l] (the family's
second moments, :func:`grainstress.theory.lattice_walks.qq_moments`) enters.  No continuum
limit, no fit: the simulation must reproduce them within its error bars.

* :func:`mean_response`: <G(x, y, t)> is the fixed-q propagation of the unit source (eq. ``Q2``
  on the lattice: every path meets each grain once, so its weight averages to Π 1/N).
* :func:`weight_covariance`: K_t(Δ) = <w_i w_{i+Δ}> - <w>² on a periodic W × W layer, by the
  exact recursion of the second moments,

      K_{t+1}(Δ) = Σ_{k,l} c_kl(Δ) K_t(Δ + o_k - o_l) + <w>_t² (Σ_{k,l} c_kl(Δ) - 1),

  c_kl(Δ) = E[q_k q_l] where the two legs leave one grain (Δ = o_l - o_k), 1/N² otherwise
  (o_k: the axial offset of leg k; the differences o_k - o_l are the same on every row).
  Its Δ = 0 value is var(w); K_t/<w>_t² at Δ = 0 is var(u), u = w/<w>, which tends to the 1/N of
  the Gamma(N) law of eq. ``exptail`` for the uniform family: a parent shared by two children adds
  <w>²(var(u) - 1/N)/(N(N + 1)) to their covariance, zero at the Gamma(N) variance, so the
  mean-field fixed point has no covariance.
* :func:`centroid_wandering`: <[x]² + [y]²>(t) of the response's centroid from two walkers in one
  environment, as in 2D (:mod:`grainstress.theory.lattice_walks`):
  Σ_{s<t} P(Y_s = 0)·Σ_{k,l} E[q_k q_l] δ_k·δ_l, with Y the difference walk of the two
  walkers (sticky at 0) and δ_k the horizontal displacement of leg k.  Y is a 2D recurrent walk,
  P(Y_s = 0) ~ 1/s, so the wandering grows as ln t in 2+1 D (the paper's statement), where 2D has
  t^(1/2).

Units: in-layer spacings and rows; weights in grain weights.
"""
from __future__ import annotations

import numpy as np

from grainstress.formulae import lattice3d
from grainstress.formulae.bind import bind_modules

_L = bind_modules([lattice3d], {"real": np.float64, "select": np.where})


def leg_offsets(lattice: str, t: int = 0) -> np.ndarray:
    """(N, 2) axial offsets (dx, dy) of the legs of a grain of row t."""
    code = lattice3d.LATTICE_CODES[lattice]
    N = lattice3d.LATTICE_LEGS[lattice]
    return np.array([(int(_L.leg_offset_x(k, code, t)), int(_L.leg_offset_y(k, code, t))) for k in range(N)])


def leg_displacements(lattice: str) -> np.ndarray:
    """(N, 2) horizontal displacement of each leg (in-layer spacings): offset + the change of row shift."""
    code = lattice3d.LATTICE_CODES[lattice]
    o = leg_offsets(lattice, 0).astype(np.float64)
    ds = float(_L.layer_shift(code, 1) - _L.layer_shift(code, 0))
    a, b = o[:, 0] + ds, o[:, 1] + ds
    return np.stack([_L.physical_x(a, b, code), _L.physical_y(a, b, code)], axis=1)


def mean_response(lattice: str, width: int, depths, source: tuple[int, int], periodic: bool = True) -> dict:
    """{depth: (W, W) <G>}: the unit source at (x, y) = ``source`` of row 0 propagated with q = 1/N."""
    N = lattice3d.LATTICE_LEGS[lattice]
    g = np.zeros((width, width))
    g[source[1], source[0]] = 1.0
    out, want = {}, set(int(d) for d in depths)
    for t in range(max(want)):
        if t + 1 in want:
            out[t + 1] = g.copy()
        new = np.zeros_like(g)
        for dx, dy in leg_offsets(lattice, t):
            if periodic:
                new += np.roll(g, (dy, dx), axis=(0, 1)) / N
            else:
                dst = tuple(slice(max(0, d), width + min(0, d)) for d in (dy, dx))
                src = tuple(slice(max(0, -d), width - max(0, d)) for d in (dy, dx))
                new[dst] += g[src] / N
        g = new
    return out


def weight_covariance(lattice: str, width: int, height: int, qq: np.ndarray, grain_weight: float = 1.0,
                      top_mean: float = 0.0, top_var: float = 0.0, keep=()):
    """``(var_u, K)``: var(u)(d) at depths 1..height, shape (height,), and {depth: (W, W) K_d(Δ)} for the
    depths in ``keep`` ([Δy][Δx], periodic lags), on a periodic W × W layer (module docstring).

    Row 0 holds w_g + an overload of mean ``top_mean`` and variance ``top_var`` per grain, independent
    from grain to grain (uniform: top_var = 0; random: A0²).
    """
    o = leg_offsets(lattice)
    N = len(o)
    qq = np.asarray(qq, dtype=np.float64)
    K = np.zeros((width, width))
    K[0, 0] = top_var
    mu = grain_weight + top_mean
    var_u, kept, want = np.empty(height), {}, set(int(d) for d in keep)
    for t in range(height):
        var_u[t] = K[0, 0] / mu ** 2
        if t + 1 in want:
            kept[t + 1] = K.copy()
        if t == height - 1:
            break
        new = np.zeros_like(K)
        excess = np.zeros_like(K)
        for k in range(N):
            for l in range(N):
                sx, sy = int(o[k][0] - o[l][0]), int(o[k][1] - o[l][1])
                term = np.roll(K, (-sy, -sx), axis=(0, 1)) / N ** 2      # K_t(Δ + o_k - o_l)
                j = ((-sy) % width, (-sx) % width)                         # Δ = o_l - o_k: one grain
                term[j] = qq[k, l] * K[0, 0]
                excess[j] += qq[k, l] - 1.0 / N ** 2
                new += term
        K = new + mu * mu * excess
        mu += grain_weight
    return var_u, kept


def radial_covariance(K: np.ndarray, lattice: str, max_lag: int) -> np.ndarray:
    """(max_lag + 1,) the mean of K(Δ) over the lag vectors of each annulus r <= |Δ| < r + 1, as the
    observable ``corr_radial`` bins them (:func:`grainstress.observables.radial.lag_vectors`)."""
    from grainstress.observables.radial import lag_vectors, radial_mean

    di, dj, k = lag_vectors(lattice, max_lag)
    W = K.shape[0]
    return radial_mean(K[dj % W, di % W][None, :], k, max_lag + 1)[0]


def centroid_wandering(lattice: str, qq: np.ndarray, t_max: int) -> np.ndarray:
    """<[x]² + [y]²> of the response's centroid at depths 1..t_max (t = 0..t_max-1 rows below the
    source), in in-layer spacings², exactly (module docstring).  Shape (t_max,).

    P(Y_s = 0) by renewal: Y moves by the free law F (two independent legs) away from 0 and by M
    (two legs of one grain) at 0, so u_s = P(Y_s = 0) = P_F(X_s = 0) + Σ_{r<s} u_r Σ_j (M_j - F_j)
    P_F(X_{s-1-r} = -step_j), with the free walk's P_F from its characteristic function on a torus
    wider than its support (exact: no aliasing).  Cost O(t_max³); a few seconds at t_max = 256.
    """
    o = leg_offsets(lattice)
    N = len(o)
    qq = np.asarray(qq, dtype=np.float64)
    delta = leg_displacements(lattice)
    same_step = float(np.einsum("kl,ki,li->", qq, delta, delta))       # E[step_1·step_2 | one grain]
    law: dict[tuple, list] = {}
    for k in range(N):
        for l in range(N):
            f_m = law.setdefault((int(o[k][0] - o[l][0]), int(o[k][1] - o[l][1])), [0.0, 0.0])
            f_m[0] += 1.0 / N ** 2                                      # apart: two independent legs
            f_m[1] += qq[k, l]                                          # together: legs of one grain
    steps = np.array(list(law), dtype=np.float64)
    F = np.array([v[0] for v in law.values()])
    D = np.array([v[1] - v[0] for v in law.values()])
    L = 2 * t_max + 3
    kx, ky = np.meshgrid(2 * np.pi * np.fft.fftfreq(L), 2 * np.pi * np.fft.fftfreq(L), indexing="xy")
    phase = lambda z: np.exp(1j * (kx * z[0] + ky * z[1]))              # noqa: E731
    Fhat = sum(f * np.conj(phase(z)) for f, z in zip(F, steps))
    Z = [np.zeros(2)] + [-z for z in steps]                             # P_F(X_n = 0) and P_F(X_n = -step_j)
    E = np.stack([phase(z) for z in Z])
    P = np.empty((t_max, len(Z)))
    Fn = np.ones_like(Fhat)
    for n in range(t_max):
        P[n] = np.real(np.tensordot(E, Fn, axes=2)) / (L * L)
        Fn = Fn * Fhat
    dn = P[:, 1:] @ D                                                   # Σ_j D_j P_F(X_n = -step_j)
    u = np.empty(t_max)
    for s in range(t_max):
        u[s] = P[s, 0] + (u[:s][::-1] @ dn[:s] if s else 0.0)
    return np.concatenate([[0.0], np.cumsum(u)[:-1]]) * same_step
