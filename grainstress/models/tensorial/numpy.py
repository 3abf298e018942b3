"""The tensorial row step (three-leg, de Gennes and presets) on the NumPy reference backend.

Vectorised over (batch, width); rows are a Python loop.  Each parent emits
with its own coefficients (:mod:`grainstress.models.tensorial.formulae.emission`); a child
sums, in this order, body + T(+1) of its left parent + T(0) of its own
parent + T(-1) of its right parent.  Coefficients are computed once per
grain and used for both channels (loaded and response) and both components.
Noise draws follow the stream/draw allocation of
:mod:`grainstress.models.tensorial.plan`.  With a no-tension rule (``plan.no_tension``) the
outer legs of every parent pass through the rule's formulae before the middle leg takes the
remainder; the response channel reuses the loaded channel's decisions (tangent response).
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from grainstress.backends.numpy.base import ReferenceKernel
from grainstress.models.tensorial.formulae import noise
from grainstress.models.tensorial.formulae import emission as tensorial
from grainstress.formulae.bind import bind_modules
from grainstress.models.tensorial.plan import STREAM_COEF, STREAM_P, Coef, TPlan
from grainstress.backends.contract import NUMPY_BUDGET_BYTES
from grainstress.backends.numpy.prims import namespace
from grainstress.backends.contract import BatchResult
from grainstress.models.tensorial.numpy_observe import TensorObservers


def tensor_namespace(precision: str) -> dict:
    """The q-model's NumPy names plus those the noise laws need (``sqrt``, ``cos``, ``tan``, ``maximum``)."""
    ns = namespace(precision)
    ns.update({"sqrt": np.sqrt, "cos": np.cos, "tan": np.tan, "maximum": np.maximum})
    return ns


_F = {p: bind_modules([tensorial, noise], tensor_namespace(p)) for p in ("float32", "float64")}


class TKernel(ReferenceKernel):
    """NumPy kernel of every tensorial model, specialised on a :class:`TPlan`.

    State of one channel: ``(F_t, F_x)``, each (batch, width) in the plan's precision.
    """

    # about twice the q-model's working set per channel: two components, six legs in flight
    batch_budget_bytes = NUMPY_BUDGET_BYTES // 2

    def __init__(self, plan: TPlan):
        super().__init__(plan)
        self.F = _F[plan.precision]
        real, W = self.real, plan.width
        self.r = real(plan.r)
        self.cols = np.arange(W)
        # side-textured coefficients do not change from row to row: one (width,) row each
        self._side = {c.name: self.F.coefficient(real(0.0), real(c.mean),
                                                 self.F.side_sign(self.cols, c.centre)).astype(real)
                      for c in plan.coefs if c.kind == "side"}
        # band noises: the phase table (n x mod W)/W of their modes, the same for every block: (modes, W)
        self._phases = {c.name: self._band_phases(c.modes) for c in plan.coefs if c.law == "band"}
        self._cache: tuple | None = None

    # -- random numbers -----------------------------------------------------
    def noise_uniforms(self, rs: np.ndarray, t: int) -> dict[int, np.ndarray]:
        """Uniforms of every draw index used on row t, expanded from blocks to columns: {draw: (B, W)}."""
        p = self.plan
        lx, W = p.corr_columns, p.width
        nb = -(-W // lx)
        out = {}
        for c in p.coefs:
            for d in c.draws:
                if d in out:
                    continue
                if c.law == "band":                          # the M phases of the block: (B, M)
                    out[d] = self._band_uniforms(rs, t // p.corr_rows, d, c.modes)
                else:
                    u = self._uniforms(rs, t // p.corr_rows, d, STREAM_COEF, nb)
                    out[d] = u if lx == 1 else np.repeat(u, lx, axis=1)[:, :W]
        return out

    def _band_uniforms(self, rs: np.ndarray, block: int, d: int, modes: int) -> np.ndarray:
        """The phases u_n of a band noise, (B, modes); antithetic pairs share pair k's draw, the odd one
        shifted by 1/2 (cos 2π(φ + u + 1/2) = -cos 2π(φ + u))."""
        if not self.plan.antithetic:
            return self._uniforms(rs, block, d, STREAM_COEF, modes)
        u = self._uniforms(rs // 2, block, d, STREAM_COEF, modes)
        return self.F.antithetic_phase(u, (rs % 2).astype(self.real)[:, None])

    def _band_phases(self, modes: int) -> np.ndarray:
        """(n x mod W)/W for n = 1..modes and every column x, shape (modes, W): exact integers, then one division."""
        n = np.arange(1, modes + 1)[:, None]
        return ((n * self.cols[None, :]) % self.plan.width / self.plan.width).astype(self.real)

    # -- the top row ----------------------------------------------------------
    def top(self, rs: np.ndarray):
        """Row 0: F_t = w_g + overload, F_x = 0; response g_t = δ(i - source), g_x = 0.  Shapes (B, W)."""
        B, W = len(rs), self.plan.width
        ft = self.loaded_top(rs, self.body(0))
        fx = np.zeros((B, W), dtype=self.real)
        g = (self.unit_source(B), np.zeros((B, W), dtype=self.real)) if self.plan.response else None
        return (ft, fx), g

    def body(self, t: int):
        """Grain weight of every column of row t: w_g, or w_g inside the pile |i - x_c| <= c (t + cap)."""
        p, real = self.plan, self.real
        if not p.pile_c:
            return np.full(p.width, p.grain_weight, dtype=real)
        inside = np.abs(np.arange(p.width) - p.pile_center) <= p.pile_c * (t + p.pile_cap) + 1e-9
        return np.where(inside, real(p.grain_weight), real(0.0))

    # -- coefficients of every grain of a row ---------------------------------
    def coefficients(self, rs: np.ndarray, t: int) -> SimpleNamespace:
        """(dt, dx, eta, etap, mu, mup) of the parents of row t: scalars or (B, W) arrays; mu/mup None when absent.

        Rows of one noise block (``corr_rows``) share their coefficients: they are computed once.
        """
        p = self.plan
        # rows of one noise block share coefficients; without noise every row does
        key = (t // p.corr_rows if p.noise_slots else 0, int(rs[0]), len(rs))
        if self._cache is not None and self._cache[0] == key and not p.random_p:
            return self._cache[1]
        F, real = self.F, self.real
        c = p.coef
        u = self.noise_uniforms(rs, t) if p.noise_slots else {}
        val = {name: self._coef(c[name], u) for name in c}
        out = SimpleNamespace(dt=real(p.spread_t), dx=real(p.spread_x), eta=val["eta"], etap=val["eta_prime"],
                              mu=val["mu"], mup=val["mu_prime"])
        if p.random_p:
            pp = F.p_uniform(self._uniforms(rs, t, 0, STREAM_P), real(p.p_value))
            out.dt = F.three_leg_spread(pp)
            out.eta = F.three_leg_eta(pp, real(p.tan2))
        self._cache = (key, out)
        return out

    def _coef(self, c: Coef, u: dict):
        F, real = self.F, self.real
        if c.kind == "constant":
            return None if c.is_zero and c.name in ("mu", "mu_prime") else real(c.mean)
        if c.kind == "side":
            return self._side[c.name]
        d = c.draws
        if c.law == "uniform":
            v = F.noise_uniform(u[d[0]], real(c.sigma))
        elif c.law == "gaussian":
            v = F.noise_gaussian(u[d[0]], u[d[1]], real(c.sigma), real(c.zmax))
        elif c.law == "band":
            modes = F.band_mode(self._phases[c.name][None], u[d[0]][:, :, None])   # (B, M, W)
            v = F.noise_band(modes.sum(axis=1), real(c.sigma), real(c.modes))
        else:
            v = F.noise_angle(u[d[0]], real(c.sigma))
        return F.coefficient(real(c.mean), real(c.scale), v)

    # -- emission to the next row ---------------------------------------------
    def emit(self, state, c, body, rule=None):
        """Row t+1 of one channel from its parents' state and coefficients.

        Returns ((F_t, F_x) of the children, lost) with lost = (outflow of F_t, outflow of F_x),
        each (B, 2) = (left, right) for open sides, or None for periodic sides.  ``rule``: the
        no-tension decisions to apply (:meth:`emit_rule`); None decides them from ``state``.
        """
        new, lost, _ = self.emit_rule(state, c, body, rule)
        return new, lost

    def emit_rule(self, state, c, body, rule=None):
        """:meth:`emit`, and the no-tension decisions (side, full) it applied (None without a rule).

        The response channel passes the loaded channel's decisions (its tangent response).
        """
        F, real, r = self.F, self.real, self.r
        ft, fx = state
        rft = F.scaled_flux(r, c.etap, fx) if c.mup is None else F.scaled_flux2(r, c.etap, fx, c.mup, ft)
        rfx = F.scaled_flux(r, c.eta, ft) if c.mu is None else F.scaled_flux2(r, c.eta, ft, c.mu, fx)
        legs = [(F.emit_plus(d, f, rf), F.emit_minus(d, f, rf)) for f, d, rf in ((ft, c.dt, rft), (fx, c.dx, rfx))]
        if self.plan.no_tension:
            rule, legs = self._no_tension(state, legs, rule)
        new, lost = [], []
        for f, (tp, tm), b in zip(state, legs, (np.asarray(body, dtype=real), real(0.0))):
            t0 = F.emit_rest(f, tp, tm)
            from_left, from_right, out = self._shift(tp, tm)
            new.append(F.child(b, from_left, t0, from_right).astype(self.real, copy=False))
            lost.append(out)
        return tuple(new), (None if self.plan.periodic else tuple(lost)), rule

    def _no_tension(self, state, legs, rule):
        """The outer legs after the plan's no-tension rule; ``rule`` (side, full) or None (decided here)."""
        F, real = self.F, self.real
        (tp, tm), (xp, xm) = legs
        ft, fx = state
        if rule is None:
            side = F.tension_side(tp, tm)
            full = F.rests_on_one(side) if self.plan.no_tension == "arch" else F.outside_cone(side, tp, tm, ft)
            rule = (side, full)
        side, full = rule
        kt = F.kept_t(full, ft, F.opened_moment(side, tp, tm))
        kx = F.kept_x(full, fx, xp, xm)
        one = real(1.0)
        return rule, [(F.reopened(side, one, kt, tp), F.reopened(side, -one, kt, tm)),
                      (F.reopened(side, one, kx, xp), F.reopened(side, -one, kx, xm))]

    def _shift(self, tp, tm):
        """(T(+1) arriving from the left parent, T(-1) arriving from the right parent, outflow (B, 2) or None)."""
        if self.plan.periodic:
            return np.roll(tp, 1, axis=1), np.roll(tm, -1, axis=1), None
        z = np.zeros_like(tp[:, :1])
        lost = np.stack([tm[:, 0].astype(np.float64), tp[:, -1].astype(np.float64)], axis=1)
        return np.concatenate([z, tp[:, :-1]], axis=1), np.concatenate([tm[:, 1:], z], axis=1), lost

    # -- one batch ------------------------------------------------------------
    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p = self.plan
        rs = np.arange(r0, r1, dtype=np.int64)
        calls0 = self.rng_calls
        self._cache = None
        obs = TensorObservers(p, r0, r1)
        f, g = self.top(rs)
        for t in range(p.height):
            obs.row_tensor(t, f, g)
            if t == p.height - 1:
                break
            c = self.coefficients(rs, t)
            f, lost, rule = self.emit_rule(f, c, self.body(t + 1))
            obs.outflow_tensor(t, lost)
            if g is not None:
                g, _ = self.emit(g, c, 0.0, rule)
        res = BatchResult(r0, r1, obs.granules(), obs.samples, obs.fields)
        res.rng_calls = self.rng_calls - calls0
        return res
