"""Figures of the tensorial theory (section 3): ``Gwdfig``, ``Gsdfig``, ``Cvectfig``.

Parameters: c0² = 0.6, ℓ_t = ℓ_x = a = 1 (the paper's footnote, σ_c ≈ 0.57),
weak disorder σ/σ_c = 0.32 for ``Gwdfig``.  Until the tensorial models are
simulated these figures show theory only (``Figure.simulated = False``).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..theory import B_tensorial_2d, R_x, renormalised, sigma_c
from ..theory.tensorial import gamma_critical, lambda_critical, R_critical_x
from .figure import Figure, axes, save

C0SQ = 0.6


def Gwdfig(size: str, out: Path) -> Figure:
    sig = 0.32 * sigma_c(C0SQ)
    cR, alpha, gamma = renormalised(C0SQ, sig)
    t = 200.0
    ghat = gamma - 1j * cR * alpha
    scale = 2 * np.sqrt(4 * np.pi * abs(ghat) * t)
    x = np.linspace(-1.6 * cR * t, 1.6 * cR * t, 2001)
    R = R_x(x, t, cR, alpha, gamma) * scale
    xi_minus = (x - cR * t) / np.sqrt(4 * abs(ghat) * t)
    plt, fig, ax = axes(2)
    ax[0, 0].plot(x, R, "k-", lw=1)
    ax[0, 0].set_xlabel("x")
    ax[0, 0].set_ylabel(r"$2\sqrt{4\pi|\hat\gamma| t}\,R(x,t)$")
    right = (xi_minus > -4) & (xi_minus < 4)
    ax[0, 1].plot(xi_minus[right], R[right], "k-", lw=1)
    ax[0, 1].axhline(0, color="0.6", lw=0.5)
    ax[0, 1].set_xlabel(r"$\xi_-$")
    path = save(plt, fig, out / "Gwdfig.png")
    return Figure("Gwdfig", path, f"Averaged response for weak disorder σ/σ_c = 0.32 (c0² = 0.6; c_R = {cR:.3f}, "
                  f"α = {alpha:.3f}, γ = {gamma:.3g}), eq. Gvw, rescaled by 2(4π|γ̂|t)^1/2; right: the right-hand "
                  "peak against ξ−, asymmetric and negative around ξ− = 2.",
                  {"x": x, "R_scaled": R, "xi_minus": xi_minus}, simulated=False)


def Gsdfig(size: str, out: Path) -> Figure:
    lam, gam = lambda_critical(C0SQ), gamma_critical(C0SQ)
    plt, fig, ax = axes()
    data = {}
    for t in (100.0, 400.0, 1600.0):
        xi = np.linspace(-4, 4, 801)
        x = xi * lam * t ** (2 / 3)
        R = R_critical_x(x, t, lam, gam) * lam * t ** (2 / 3)
        ax[0, 0].plot(xi, R, lw=1, label=f"t = {t:g}")
        data[f"xi_{t:g}"], data[f"R_{t:g}"] = xi, R
    ax[0, 0].set_xlabel(r"$\xi = x/(\lambda t^{2/3})$")
    ax[0, 0].set_ylabel(r"$\lambda t^{2/3} R$")
    ax[0, 0].legend(fontsize=7)
    path = save(plt, fig, out / "Gsdfig.png")
    return Figure("Gsdfig", path, "Response at critical disorder (c_R = 0), eq. Pvs, against ξ = x/(λ t^{2/3}): "
                  "the two peaks have merged into one broad peak of width ∝ t^{2/3}.", data, simulated=False)


def Cvectfig(size: str, out: Path) -> Figure:
    sig = 0.32 * sigma_c(C0SQ)
    cR, _, gamma = renormalised(C0SQ, sig)
    t = 100.0
    x = np.linspace(0, 3 * cR * t, 600)
    B = B_tensorial_2d(x, t, cR, gamma)
    plt, fig, ax = axes()
    ax[0, 0].plot(x, B, "k-", lw=1)
    ax[0, 0].axvline(2 * cR * t, color="0.6", lw=0.5, ls="--")
    ax[0, 0].set_xlabel("x")
    ax[0, 0].set_ylabel("B(x,t)")
    path = save(plt, fig, out / "Cvectfig.png")
    return Figure("Cvectfig", path, "Tensorial correlation B(x,t) = C(0,t) - C(x,t) under a random overload "
                  f"(eq. Cohv, t = {t:g}): a dip of B (a peak of C) at x = 2 c_R t (dashed).",
                  {"x": x, "B": B, "two_cR_t": np.array(2 * cR * t)}, simulated=False)
