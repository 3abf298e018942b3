"""Figure ``notension`` (beside ``histo3leg``): the three-leg model of fig. ``histo3leg`` with the no-tension rules.

Issue 17 §4: the paper leaves negative forces as "the major unsolved problem" and asks for "an
additional rule ... if the weight becomes locally negative" (section ``numerics``).  The rules
(``model.no_tension``, :mod:`grainstress.models.tensorial.formulae.emission`): ``open_legs`` (a
leg that would pull opens and the grain's (F_t, F_x) goes down its two remaining legs, the
first moment of F_t kept) and ``arch`` (the grain rests on the opposite outer leg alone).  The
same scene as ``histo3leg`` at p_M = 1 (maximal disorder, where 4 % of the forces are negative
without a rule), three runs: rule off (negatives removed, as ``histo3leg``), ``open_legs``,
``arch``.

Panels: (a) P(u), u = σzz/⟨σzz⟩ at depth 256, log scale, with the tail form exp(-(u/s)^β) fitted
by maximum likelihood above u = 1.5 (:func:`grainstress.observables.tail.fit_tail_counts`; no
error bar on β: a silo's sites are correlated); (b) the small-force region u < 1.5 on a linear
scale, the region the paper "cannot study reliably" because of the negative forces; (c) the
averaged response R(x, t) at depth 128 (the tangent response under a rule: the loaded run's
decisions applied to a small load at the source), with the bare cone ±c0·t of the mean
coefficients, c0 = (1 - p_M/2)^½·tan ψ (eq. ``equiF2`` after ``wemicro2``; exact for the averaged
response without a rule, the Itô argument of eq. ``Q2``).  Error bars: standard errors between
realisations (granules of 32).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from grainstress import run
from grainstress.observables.layout import response_x
from grainstress.report.figure import Figure, axes, save, scene
from grainstress.report.tensorial_figures import _histo3leg_curve

RULES = ("off", "open_legs", "arch")
DEPTHS = (128, 256)
RESPONSE_DEPTH = 128


def notension(size: str, out: Path) -> Figure:
    full = {"silo.width": 1000, "ensemble.realisations": 256}
    ci = {} if size == "full" else {"ensemble.realisations": 128}
    fig, ax = axes(ncols=3)
    a, b, c = ax[0]
    data: dict = {}
    for rule in RULES:
        s = scene("three-leg-pM1", size, full, **{
            "model.no_tension": rule, "silo.height": DEPTHS[-1], "observe.depths": list(DEPTHS),
            "observe.response": {"depths": [RESPONSE_DEPTH], "samples": 0}, **ci})
        W, R, p_max, tan_psi = s.silo.width, s.ensemble.realisations, s.model.p.p_max, s.model.tan_psi
        res = run(s)
        ds = res.dataset
        data.update(measure(ds, rule))
        h = ds.sel(hist_depth=DEPTHS[-1])
        data.update(_histo3leg_curve(a, h, rule, f"{rule}: neg. {100 * data[f'negative_{rule}_{DEPTHS[-1]}']:.1f} %"))
        u, p = data[f"u_{rule}"], data[f"P_{rule}"]
        small = u < 1.5
        b.errorbar(u[small], p[small], yerr=data[f"P_sem_{rule}"][small], fmt="o-", ms=2.5, lw=0.8, label=rule)
        x = response_x(res.plan, RESPONSE_DEPTH)
        order = np.argsort(x)
        x = x[order]
        resp = ds.response_mean.sel(response_depth=RESPONSE_DEPTH).values[order]
        sem = ds.response_sem.sel(response_depth=RESPONSE_DEPTH).values[order]
        c.errorbar(x, resp, yerr=sem, fmt="-", lw=0.8, elinewidth=0.4, label=rule)
        data.update({f"x_{rule}": x, f"R_{rule}": resp, f"R_sem_{rule}": sem, **peaks(x, resp, rule)})
    c0t = np.sqrt(1.0 - 0.5 * p_max) * tan_psi * (RESPONSE_DEPTH - 1)
    data["c0t"] = np.array(c0t)
    a.set_yscale("log")
    a.set_ylim(1e-5 if size == "full" else 1e-4, 3.0)
    a.set_xlim(0.0, 6.0)
    a.set_xlabel(r"$u = \sigma_{zz}/\langle\sigma_{zz}\rangle$")
    a.set_ylabel("P(u) (rule off: negative forces removed)")
    a.legend(fontsize=7, frameon=False, title=f"(a) depth {DEPTHS[-1]}; lines: " + r"$e^{-(u/s)^\beta}$",
             title_fontsize=7)
    b.set_xlim(0.0, 1.5)
    b.set_ylim(0.0, None)
    b.set_xlabel("u")
    b.set_ylabel("P(u)")
    b.legend(fontsize=7, frameon=False, title="(b) small forces", title_fontsize=7)
    for s_ in (-1, 1):
        c.axvline(s_ * c0t, color="k", lw=0.5, ls="--")
    c.axhline(0, color="k", lw=0.4)
    c.set_xlim(-1.6 * c0t, 1.6 * c0t)
    c.set_xlabel("x (columns)")
    c.set_ylabel(f"R(x, t={RESPONSE_DEPTH - 1})")
    c.legend(fontsize=7, frameon=False, title="(c) dashed: bare cone ±c0 t", title_fontsize=7)
    path = save(fig, out / "notension.png")
    d = DEPTHS[-1]
    num = {r: (100 * float(data[f"negative_{r}_{d}"]), float(data[f"var_{r}_{d}"]), 100 * float(data[f"small_{r}_{d}"]),
               float(data[f"beta_{r}"]), float(data[f"peak_m_{r}"]), float(data[f"peak_p_{r}"])) for r in RULES}
    cap = (f"Three-leg model, p uniform on [0, {p_max:g}], periodic silos of width {W}, {R} realisations, "
           f"with the no-tension rules of issue 17 (model.no_tension). At depth {d} (rule: negative fraction, "
           "var(u), P(u < 0.1), tail β fitted above u = 1.5): "
           + "; ".join(f"{r}: {n:.1f} %, {v:.2f}, {s_:.1f} %, β = {bt:.2f}" for r, (n, v, s_, bt, _, _) in num.items())
           + f". The rules remove the negative forces by construction. open_legs narrows P(u) and empties "
           "the small-force region, arch (a grain resting on one leg, as the local arches that give the "
           "scalar model its exponential tail) broadens it towards an exponential-like tail and fills "
           f"P(u -> 0). The averaged response keeps its two peaks (at depth {RESPONSE_DEPTH}: "
           + ", ".join(f"{r} x = {m:.0f}, {p_:.0f}" for r, (_, _, _, _, m, p_) in num.items())
           + f"; bare cone ±c0 t = ±{c0t:.0f}).")
    return Figure("notension", path, cap, data, figure=fig)


def measure(ds, rule: str) -> dict:
    """Per histogram depth d: the negative fraction, var(u), P(u < 0.1) and P(u < 0.3) over all sites."""
    out = {}
    for d in ds.hist_depth.values:
        h = ds.sel(hist_depth=d)
        n = h.hist_counts.values.astype(float)
        u = h.w_bin.values
        du = float(u[1] - u[0])
        total = n.sum() + float(h.hist_under) + float(h.hist_over)
        k1, k3 = int(round(0.1 / du)), int(round(0.3 / du))
        out.update({f"negative_{rule}_{d}": np.array(float(h.hist_negative_fraction)),
                    f"var_{rule}_{d}": np.array(float(h.hist_u_var)),
                    f"small_{rule}_{d}": np.array(n[:k1].sum() / total),
                    f"small3_{rule}_{d}": np.array(n[:k3].sum() / total)})
    return out


def peaks(x: np.ndarray, resp: np.ndarray, rule: str) -> dict:
    """The maximum of the averaged response on each side of the source, and its value there and at the source."""
    left, right = x < 0, x > 0
    il, ir = np.argmax(np.where(left, resp, -np.inf)), np.argmax(np.where(right, resp, -np.inf))
    centre = float(np.mean(resp[np.abs(x) < 3]))
    return {f"peak_m_{rule}": np.array(x[il]), f"peak_p_{rule}": np.array(x[ir]),
            f"peak_height_m_{rule}": np.array(resp[il]), f"peak_height_p_{rule}": np.array(resp[ir]),
            f"centre_{rule}": np.array(centre)}
