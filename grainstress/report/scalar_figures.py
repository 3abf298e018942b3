"""Section 2 figures from q-model simulations: ``repscalar``, ``CFCfig``, ``CSCfig``.

Units: x in column spacings (twice the paper's a for N = 2), depth t in rows.
For N = 2 uniform q: v = 2q - 1 is uniform on [-1, 1], σ² = 1/3, and the
bare diffusion constant is D0 = a²/2τ = 1/8 column²/row.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from grainstress import run
from grainstress.observables.layout import response_x
from grainstress.theory import B_constant_overload, B_random_overload, lattice_G0
from grainstress.report.figure import Figure, axes, save, scene

SIGMA2_UNIFORM = 1.0 / 3.0
A_HALF = 0.5        # the paper's lattice spacing a, in columns (N = 2)
D0_N2 = 1.0 / 8.0


def repscalar(size: str, out: Path) -> Figure:
    """Averaged and unaveraged response of the Chicago model (paper: 5000 samples)."""
    s = scene("repscalar", size, {"ensemble.realisations": 5000})
    R, H = s.ensemble.realisations, s.silo.height
    res = run(s)
    ds = res.dataset
    x = response_x(res.plan, H)
    order = np.argsort(x)
    x = x[order]
    avg = ds.response_mean.sel(response_depth=H).values[order]
    one = ds.response_samples.isel(sample=0).sel(response_depth=H).values[order]
    g0 = lattice_G0(2, H - 1, x)
    fig, ax = axes()
    a = ax[0, 0]
    a.plot(x, one, "-", lw=0.7, color="0.5", label="one realisation")
    a.plot(x, avg, "o", ms=2.5, label=f"average of {R}")
    a.plot(x, g0, "k-", lw=1, label="G0, eq. Q2 (exact lattice kernel)")
    a.set_xlabel("x (columns)")
    a.set_ylabel(f"G(x, t={H})")
    a.set_xlim(-40, 40)
    a.legend(fontsize=8)
    path = save(fig, out / "repscalar.png")
    return Figure("repscalar", path, f"Averaged (points) and unaveraged (grey) response of the q-model at depth "
                  f"{H}, with the exact lattice kernel G0 (eq. Q2). The single realisation is positive "
                  "everywhere and far from self-averaging.",
                  {"x": x, "average": avg, "single": one, "G0": g0})


def _correlation_run(name, size):
    return run(scene(name, size, {"ensemble.realisations": 4096})).dataset


def CFCfig(size: str, out: Path) -> Figure:
    """B(x,t) = C(0,t) - C(x,t) under a random overload, rescaled by A0²/sqrt(8π D_R t)."""
    ds = _correlation_run("CFCfig", size)
    return _b_figure(ds, out, "CFCfig",
                     lambda x, t, DR=None: B_random_overload(x, t, D0_N2, np.sqrt(SIGMA2_UNIFORM), a=A_HALF,
                                                             A0=1.0, DR=DR),
                     "random overload (eq. CFC)")


def CSCfig(size: str, out: Path) -> Figure:
    """B(x,t) under a constant overload B0, rescaled by its large-x plateau."""
    ds = _correlation_run("CSCfig", size)
    # a physical uniform load W0 = 1 is the paper's B0^2 = 2π W0^2 (theory NOTES)
    return _b_figure(ds, out, "CSCfig",
                     lambda x, t, DR=None: B_constant_overload(x, t, D0_N2, np.sqrt(SIGMA2_UNIFORM), a=A_HALF,
                                                               B0=np.sqrt(2 * np.pi), DR=DR),
                     "constant overload (eq. CSC)")


def _b_figure(ds, out: Path, name, theory, what) -> Figure:
    fig, ax = axes()
    a = ax[0, 0]
    data = {}
    for t in ds.corr_depth.values:
        C = ds.correlation.sel(corr_depth=t).values
        lag = ds.lag.values
        B = C[0] - C
        ito = theory(np.maximum(lag, 1e-9), float(t), DR=D0_N2)
        strat = theory(np.maximum(lag, 1e-9), float(t))
        ito[0] = strat[0] = 0.0
        # shapes are compared: each normalised by its value at the largest lag (the plateau)
        line = a.plot(lag, B / B[-1], "o", ms=2.5, label=f"simulation, t = {t}")[0]
        a.plot(lag, ito / ito[-1], "-", lw=1, color=line.get_color(), label=f"Itô reading (D_R -> D0), t = {t}")
        a.plot(lag, strat / strat[-1], "--", lw=0.8, color=line.get_color(), label=f"Stratonovich (D_R), t = {t}")
        data[f"lag_{t}"], data[f"B_{t}"], data[f"ito_{t}"], data[f"strat_{t}"] = lag, B, ito, strat
    a.set_xlabel("x (columns)")
    a.set_ylabel("B(x,t) / B(x_max,t)")
    a.legend(fontsize=8)
    path = save(fig, out / f"{name}.png")
    return Figure(name, path, f"B(x,t) = C(0,t) - C(x,t) for a {what}, simulation (points) and theory "
                  "(lines), each normalised by its value at the largest lag. Dashed: the paper's continuum "
                  "(Stratonovich) result; solid: the same formula with D_R -> D0, the Itô reading that fits the "
                  "discrete Chicago model (the paper: 'very similar'). Either way the scalar correlation is "
                  "structureless: a jump at one lattice spacing, then a monotone rise to a plateau over "
                  "x ~ sqrt(8 D t). The continuum asymptotics do not fit the lattice quantitatively at these t.",
                  data)

