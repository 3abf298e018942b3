"""Exact results of the discrete q-model from pairs of walkers in one environment.

The response G(x,t) of one realisation is the law of a walker that, at each
grain, takes leg k with probability q_k of that grain (eq. ``Q1``).  Two
walkers in the *same* realisation move independently while apart and share
the grain's q when they meet.  This gives the centroid wandering of section
2.4 exactly on the lattice (no continuum limit, no fit):

    <[x]²>(t) = Σ_{s<t} P(Y_s = 0) · Σ_{k,l} δ_k δ_l E[q_k q_l]

where Y = X_1 - X_2 is the difference walk (sticky at 0: when the walkers
meet they take the same leg with probability Σ_k E[q_k²]) and
δ_k = k - (N-1)/2 is the displacement of leg k in column spacings.  The
paper's <[x]²> ∝ t^(1/2) is its large-t limit (the local time of Y at 0).
"""
from __future__ import annotations

import numpy as np


def qq_moments(family: str, N: int) -> np.ndarray:
    """E[q_k q_l] (N x N) for the families where it is known in closed form.

    ``uniform`` (Dirichlet(1,..,1)): E[q_k²] = 2/(N(N+1)), E[q_k q_l] = 1/(N(N+1));
    ``binary``: δ_kl/N; ``fixed``: 1/N².
    """
    if family == "uniform":
        m = np.full((N, N), 1.0 / (N * (N + 1)))
        np.fill_diagonal(m, 2.0 / (N * (N + 1)))
        return m
    if family == "binary":
        return np.eye(N) / N
    if family == "fixed":
        return np.full((N, N), 1.0 / N ** 2)
    raise ValueError(f"no closed form for E[q_k q_l] of family {family!r}; pass it explicitly")


def centroid_variance(N: int, qq: np.ndarray, t_max: int) -> np.ndarray:
    """<[x]²> after t = 0..t_max-1 steps (depth t+1), in column spacings², exactly.

    ``qq`` is E[q_k q_l] (N x N), with Σ_l E[q_k q_l] = 1/N (so <q_k> = 1/N).
    Shape (t_max,).
    """
    qq = np.asarray(qq, dtype=float)
    delta = np.arange(N) - (N - 1) / 2.0
    # integer leg offsets suffice for Y: the stagger of even N cancels in X1 - X2
    steps = np.arange(N)
    free = np.zeros(2 * N - 1)            # Y step law while apart: difference of two independent legs
    for k in steps:
        for l in steps:
            free[k - l + N - 1] += 1.0 / N ** 2
    met = np.zeros(2 * N - 1)             # Y step law at Y = 0: legs drawn jointly from E[q_k q_l]
    for k in steps:
        for l in steps:
            met[k - l + N - 1] += qq[k, l]    # P(legs k, l | same grain) = E[q_k q_l]
    same_step = float(delta @ qq @ delta)   # E[step_1 step_2 | same grain]
    L = 2 * (N - 1) * t_max + 1
    c = L // 2
    P = np.zeros(L)
    P[c] = 1.0
    out = np.empty(t_max)
    acc = 0.0
    for s in range(t_max):
        out[s] = acc
        acc += P[c] * same_step
        p0 = P[c]
        P[c] = 0.0
        new = np.convolve(P, free, mode="same")
        new[c - (N - 1): c + N] += p0 * met
        P = new
    return out
