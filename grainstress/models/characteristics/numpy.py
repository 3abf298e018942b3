"""The characteristics network (section ``numerics``) on the NumPy reference backend.

Vectorised over (batch, width); generations are a Python loop.  One
generation step (:meth:`CKernel.step`) draws each point's speed once
(stream ``STREAM_SPEED``), places every child at the crossing of its
parents' characteristics (or on the later parent: local arching) and sums
the two force vectors that reach it (:mod:`grainstress.models.characteristics.formulae`).
Every ``restart_generations`` generations the points are re-laid on the
regular lattice (:meth:`CKernel.restart`), written in *gather* form: site j
adds, in increasing order of the (unwrapped) index of the old points, the
parts deposited on it; the Warp kernel sums in the same order, so both
backends agree to the rounding of ``tan`` alone.  The other readings of the
restart (``model.restart``, ``restart_shear``, ``restart_at``; scene.py) are
:meth:`CKernel.restart_variant`, in the same gather form; under
``restart_at = "depth"`` each realisation keeps its count of restarts
(``Net.k``) and restarts when its generation's mean depth reaches the next
multiple of t_D.

Sandpile (:func:`pile_inside`): a child receives w_g only if its own place
(x, t) at birth lies inside the pile (the reading in
:mod:`grainstress.models.characteristics.plan`); the geometry is float64 on every
precision, the body w_g or 0 in the state's precision.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from grainstress.backends.numpy.base import ReferenceKernel
from grainstress.models.characteristics import formulae as chf
from grainstress.formulae import observe, pile
from grainstress.formulae.bind import bind_modules
from grainstress.models.characteristics.plan import STREAM_SPEED, CPlan, pile_inside
from grainstress.observables.granules import granule_counts, granule_moments
from grainstress.backends.contract import NUMPY_BUDGET_BYTES
from grainstress.backends.numpy.observe import RowObservers
from grainstress.backends.numpy.prims import namespace
from grainstress.backends.contract import BatchResult


def char_namespace(precision: str) -> dict:
    """The q-model's NumPy names plus ``tan``, ``floor``, ``maximum`` and ``absolute``."""
    ns = namespace(precision)
    ns.update({"tan": np.tan, "floor": np.floor, "maximum": np.maximum, "absolute": np.abs})
    return ns


_F = {p: bind_modules([chf, pile], char_namespace(p)) for p in ("float32", "float64")}
_O = bind_modules([chf, observe, pile], char_namespace("float64"))


@dataclass
class Net:
    """One generation of a batch: offsets (ξ, η) from (i + n/2, nτ0) and forces; each (batch, width).

    ``g`` = (g_x, g_t) of the response channel, or None; ``n`` the generation; ``k`` (batch,) the
    restarts each realisation has had (kept by the restart variants only; None: none yet).
    """

    xi: np.ndarray
    eta: np.ndarray
    f: tuple
    g: Optional[tuple]
    n: int = 0
    k: Optional[np.ndarray] = None


class CKernel(ReferenceKernel):
    """NumPy kernel of the characteristics network, specialised on a :class:`CPlan`."""

    # ξ, η, c, two channels of two components and about ten temporaries per point
    batch_budget_bytes = NUMPY_BUDGET_BYTES // 2

    def __init__(self, plan: CPlan):
        super().__init__(plan)
        self.F = _F[plan.precision]
        self.cols = np.arange(plan.width)

    # -- random numbers -----------------------------------------------------
    def speeds(self, rs: np.ndarray, n: int):
        """c of every point of generation n: (B, W), or the scalar c0 without disorder (nothing drawn)."""
        p, real = self.plan, self.real
        if not p.random:
            return real(p.c0)
        return self.F.speed(self._uniforms(rs, n, 0, STREAM_SPEED), real(p.c0), real(p.delta))

    # -- the grains' weight ---------------------------------------------------------
    def body(self, n: int, xi, eta):
        """w_g of the points of generation n at offsets (ξ, η): w_g, or in a pile w_g inside and 0 outside."""
        p, real = self.plan, self.real
        if not p.pile_c:
            return real(p.grain_weight)
        return self.F.pile_body(pile_inside(p, n, xi, eta), real(p.grain_weight))

    # -- generation 0 -----------------------------------------------------------
    def top(self, rs: np.ndarray) -> Net:
        """Regular points (ξ = η = 0), F_t = w_g + overload, F_x = 0; response g_t = δ(i - source), g_x = 0."""
        p, real = self.plan, self.real
        B, W = len(rs), p.width
        ft = self.loaded_top(rs, np.broadcast_to(self.body(0, 0.0, 0.0), (W,)).astype(real))
        zero = np.zeros((B, W), dtype=real)
        g = (zero.copy(), self.unit_source(B)) if p.response else None
        return Net(zero.copy(), zero.copy(), (zero.copy(), ft), g)

    # -- one generation -----------------------------------------------------------
    def step(self, net: Net, c) -> tuple[Net, np.ndarray]:
        """Generation n+1 from generation n and its speeds c; returns (children, arch) with arch (B, W) bool."""
        F, real = self.F, self.real
        roll = lambda a: np.roll(a, -1, axis=1) if np.ndim(a) else a  # noqa: E731  (right parent i+1)
        xi_r, eta_r, c_r = roll(net.xi), roll(net.eta), roll(c)
        s = F.crossing(net.xi, xi_r, net.eta, eta_r, c, c_r)
        arch = F.arches(s, net.eta, eta_r)
        xi = F.child_xi(net.xi, xi_r, net.eta, eta_r, c, s, arch).astype(real, copy=False)
        eta = F.child_eta(net.eta, eta_r, s, real(self.plan.tau0), arch).astype(real, copy=False)
        f = self._emit(net.f, c, self.body(net.n + 1, xi, eta), roll)
        g = None if net.g is None else self._emit(net.g, c, 0.0, roll)
        return Net(xi, eta, f, g, net.n + 1, net.k), np.asarray(arch)

    def _emit(self, fv, c, body, roll):
        """(F_x, F_t) of the children: body + right-going leg of parent i + left-going leg of parent i+1."""
        F, real = self.F, self.real
        fx, ft = fv
        tr = F.emit_t_right(ft, fx, c)
        xr = F.emit_x_right(c, tr)
        tl = F.emit_rest(ft, tr)
        xl = F.emit_rest(fx, xr)
        new_x = F.gather(real(0.0), xr, roll(xl))
        new_t = F.gather(np.asarray(body, dtype=real), tr, roll(tl))
        return new_x.astype(real, copy=False), new_t.astype(real, copy=False)

    # -- restart on the regular lattice ------------------------------------------
    def restart(self, net: Net) -> Net:
        """Cloud-in-cell deposit of every point on sites i + d, i + d + 1 (d = floor ξ), in gather form.

        Site j scans the old points i' = j - 1 - d_max ... j - d_min (unwrapped, increasing) and adds
        the part each deposits on it; the window holds every contributor, and adding the zeros of the
        others is exact, so the sum is the same whatever window contains the contributors.  A plan with
        another reading of the restart goes to :meth:`restart_variant`.
        """
        if self.plan.restart_spec is not None:
            return self.restart_variant(net)
        F, real = self.F, self.real
        d = F.cell_offset(net.xi)
        f = F.cell_fraction(net.xi, d).astype(real, copy=False)
        acc = self._gather(d, self._cic_parts(f, net.f + (net.g if net.g is not None else ())))
        zero = np.zeros_like(net.xi)
        f_new = (acc[0], acc[1])
        g_new = (acc[2], acc[3]) if net.g is not None else None
        return replace(net, xi=zero, eta=zero.copy(), f=f_new, g=g_new)

    def _cic_parts(self, f, values) -> list:
        """(left, right) = ((1 - f)·v, f·v) of every value, the left part the remainder v - f·v."""
        F, real = self.F, self.real
        parts = []
        for v in values:
            right = F.deposit_right(f, v).astype(real, copy=False)
            parts.append((F.emit_rest(v, right).astype(real, copy=False), right))
        return parts

    def _gather(self, d, parts) -> list:
        """Site j's sum of the parts deposited on it: the left part of every old point i with
        i + d_i = j, the right part of every one with i + d_i + 1 = j, in increasing unwrapped i."""
        F, real, W = self.F, self.real, self.plan.width
        lo, hi = int(d.min()), int(d.max())
        acc = [np.zeros(d.shape, dtype=real) for _ in parts]
        j = self.cols[None, :]
        for o in range(min(hi - lo + 2, W)):
            i = F.wrap(j - 1 - hi + o, W)                                     # (1, W) old point per site
            di = np.take_along_axis(d, np.broadcast_to(i, d.shape), axis=1)
            as_left = F.wrap(i + di, W) == j                                  # its site i + d is j
            as_right = F.wrap(i + di + 1, W) == j                             # its site i + d + 1 is j
            for a, (left, right) in zip(acc, parts):
                li = np.take_along_axis(left, np.broadcast_to(i, d.shape), axis=1)
                ri = np.take_along_axis(right, np.broadcast_to(i, d.shape), axis=1)
                a += np.where(as_left, li, real(0.0))
                a += np.where(as_right, ri, real(0.0))
        return acc

    def restart_variant(self, net: Net) -> Net:
        """The restart under ``plan.restart_spec`` = (rule, reset F_x, by depth) (scene.py has the readings).

        Per realisation b with k_b restarts behind it: whether it restarts now (always, or under
        ``restart_at = "depth"`` when its generation's mean depth reaches (k_b + 1)·t_D), the phase φ of
        the new lattice (``cic_staggered``: (k_b + 1 mod 2)/2, else 0) and the new η (the mean η under
        "depth", else 0); a realisation that does not restart keeps its generation as it is.
        """
        p, F, real, W = self.plan, self.F, self.real, self.plan.width
        rule, reset, by_depth = p.restart_spec
        B = net.xi.shape[0]
        k = net.k if net.k is not None else np.zeros(B, dtype=np.int64)
        if by_depth:
            eta_sum = np.cumsum(net.eta.astype(np.float64), axis=1)[:, -1]          # sequential, as Warp's
            due = _O.depth_due(_O.mean_depth(net.n, eta_sum, W, p.tau0), k, p.restart_depth)
            eta_new = (eta_sum / np.float64(W)).astype(real)
        else:
            due = np.ones(B, dtype=bool)
            eta_new = np.zeros(B, dtype=real)
        phase = (F.staggered_phase(k + 1).astype(real) if rule == "cic_staggered" else np.zeros(B, dtype=real))
        r = F.site_offset(net.xi, phase[:, None]).astype(real, copy=False) if rule == "cic_staggered" else net.xi
        values = net.f + (net.g if net.g is not None else ())
        if rule == "nearest":
            new = self._nearest(r, values)
        elif rule == "nearest_conservative":
            zero = np.zeros_like(net.xi)
            new = self._gather(F.nearest_cell(r), [(v, zero) for v in values])
        else:
            d = F.cell_offset(r)
            new = self._gather(d, self._cic_parts(F.cell_fraction(r, d).astype(real, copy=False), values))
        if reset:                                            # F_x (and g_x) of the new points: 0
            new[0] = np.zeros_like(net.xi)
            if net.g is not None:
                new[2] = np.zeros_like(net.xi)
        keep = ~due[:, None]
        pick = lambda old, v: np.where(keep, old, v).astype(real, copy=False)  # noqa: E731
        xi = pick(net.xi, np.broadcast_to(phase[:, None], net.xi.shape))
        eta = pick(net.eta, np.broadcast_to(eta_new[:, None], net.xi.shape))
        f_new = (pick(net.f[0], new[0]), pick(net.f[1], new[1]))
        g_new = (pick(net.g[0], new[2]), pick(net.g[1], new[3])) if net.g is not None else None
        return replace(net, xi=xi, eta=eta, f=f_new, g=g_new, k=k + due)

    def _nearest(self, r, values) -> list:
        """The ``nearest`` reading: site j takes the mean of the nearest old point on each side (largest
        r < 0, smallest r > 0, r = (i - j) + ξ_i), or the value of an old point at r = 0; old points
        i = j - 1 - d_max ... j + 1 - d_min of the realisation (d = floor ξ) scanned in increasing unwrapped
        i, the first winning a tie.  The window holds the nearest on each side of an ordered network; where
        rounding has put coincident points (arching) out of order, it decides between them, as on Warp."""
        F, real, W = self.F, self.real, self.plan.width
        d = F.cell_offset(r)
        lo, hi = d.min(axis=1)[:, None], d.max(axis=1)[:, None]          # (B, 1): each realisation's window
        shape = r.shape
        j = self.cols[None, :]
        found = {s: np.zeros(shape, dtype=bool) for s in "lre"}
        best = {s: np.zeros(shape, dtype=real) for s in "lr"}
        picked = {s: [np.zeros(shape, dtype=real) for _ in values] for s in "lre"}
        for o in range(int((hi - lo).max()) + 3):
            inside = o < hi - lo + 3                                          # (B, 1)
            i = np.broadcast_to(F.wrap(j - 1 - hi + o, W), shape)
            ri = F.relative_position(o - 1 - hi, np.take_along_axis(r, i, axis=1)).astype(real, copy=False)
            take = {"l": inside & (ri < 0) & (~found["l"] | (ri > best["l"])),
                    "r": inside & (ri > 0) & (~found["r"] | (ri < best["r"])),
                    "e": inside & (ri == 0) & ~found["e"]}
            for s, m in take.items():
                found[s] |= m
                if s in best:
                    best[s] = np.where(m, ri, best[s])
                for a, v in zip(picked[s], values):
                    a[...] = np.where(m, np.take_along_axis(v, i, axis=1), a)
        return [np.where(found["e"], e, F.nearest_mean(left, right)).astype(real, copy=False)
                for e, left, right in zip(picked["e"], picked["l"], picked["r"])]

    # -- one batch ------------------------------------------------------------
    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p = self.plan
        rs = np.arange(r0, r1, dtype=np.int64)
        calls0 = self.rng_calls
        obs = CharObservers(p, r0, r1)
        net = self.top(rs)
        arch = np.zeros(net.xi.shape, dtype=bool)
        for n in range(p.height):
            obs.generation(n, net, arch)
            if n == p.height - 1:
                break
            net, arch = self.step(net, self.speeds(rs, n))
            if p.restarts_at(n + 1):
                net = self.restart(net)
        res = BatchResult(r0, r1, obs.granules(), obs.samples, obs.fields)
        res.rng_calls = self.rng_calls - calls0
        return res


class CharObservers(RowObservers):
    """Observables of one generation (NumPy reference), on top of the q-model's.

    The q-model keys keep their meaning with w = F_t: ``profile``,
    ``hist_counts``/``hist_u`` (F_t/<F_t>_d; the under-flow bin counts the
    negative F_t), ``response`` (g_t binned on x), ``centroid``/``centroid2``
    ([x] = Σ g_t·x over the exact point positions, x relative to the source,
    wrapped into [-W/2, W/2)).  Added (see :mod:`grainstress.observables.layout`):
    ``profile_shear`` (F_x), ``response_shear`` (g_x binned on x),
    ``gen_depth`` (the depth t of the points, in a) and ``arch_fraction``
    (per realisation, the fraction of the generation's points born by the
    arching rule); ``pressure`` (F_t binned on x at the pressure depths, as
    the response).

    Binning on x: column j of generation n collects the points whose x is
    nearest to j + h_n, h_n = (n mod 2)/2 (the undisordered positions of that
    generation), so ``layout.response_x`` (row_shift(2, n) = h_n) gives the
    centre of every column, and without disorder every point is at a centre.
    """

    def generation(self, n: int, net: Net, arch: np.ndarray):
        p, d = self.p, n + 1
        ft = net.f[1].astype(np.float64)
        if p.profile:
            self._add("profile", granule_moments(ft, site_axes=(1,)))
            self._add("profile_shear", granule_moments(net.f[0].astype(np.float64), site_axes=(1,)))
            self._add("gen_depth", granule_moments(n * p.tau0 + net.eta.astype(np.float64), site_axes=(1,)))
            self._add("arch_fraction", granule_moments(arch.mean(axis=1)))
        if d in p.hist_depths:
            self._histogram(ft / p.nominal_means[n])
        if p.response:
            self._response(n, net)
        if d in p.pressure_depths:
            self._add("pressure", granule_moments(binned(self._columns(n, net), ft)))

    def _columns(self, n: int, net: Net) -> np.ndarray:
        """The column of every point of generation n (nearest undisordered position j + h_n), (B, W)."""
        return _O.nearest_column(self.cols, (n // 2) % self.p.width, net.xi.astype(np.float64), self.p.width)

    def _histogram(self, u: np.ndarray):
        """As the q-model's, with :func:`formulae.characteristics.hist_bin_finite` (overflowed forces go over)."""
        p = self.p
        with np.errstate(invalid="ignore"):
            b = _O.hist_bin_finite(u, p.hist_umax, p.hist_bins / p.hist_umax, p.hist_bins) + 1
        B, nb = u.shape[0], p.hist_bins + 2
        counts = np.bincount((b + nb * np.arange(B)[:, None]).ravel(), minlength=B * nb).reshape(B, nb)
        self._add("hist_counts", granule_counts(counts))
        self._add("hist_u", granule_moments(u, site_axes=(1,)))

    def _response(self, n: int, net: Net):
        p, W, d = self.p, self.p.width, n + 1
        half, h = (n // 2) % W, 0.5 * (n % 2)
        xi = net.xi.astype(np.float64)
        gx, gt = (v.astype(np.float64) for v in net.g)
        x = _O.centred_x((self.cols + half) % W + xi, h, p.response_source, W, True)
        cx = (gt * x).sum(axis=1)
        self._add("centroid", granule_moments(cx))
        self._add("centroid2", granule_moments(cx * cx))
        if d in p.response_depths:
            j = p.response_depths.index(d)
            cols = self._columns(n, net)
            bt, bx = binned(cols, gt), binned(cols, gx)
            self._add("response", granule_moments(bt))
            self._add("response_shear", granule_moments(bx))
            for r, s in self.samples.items():
                s[j] = bt[r - self.r0]


def binned(cols: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Σ of v over the points of each column, per realisation: (B, W), summed in increasing point order."""
    B, W = v.shape
    flat = (cols + W * np.arange(B)[:, None]).ravel()
    return np.bincount(flat, weights=v.ravel(), minlength=B * W).reshape(B, W)
