"""The tensorial sweep kernel: one thread per realisation sweeps a chunk of rows in one launch.

Per row t of realisation r: observe it (:mod:`.tensorial_observe`), then, if
t < H - 1, fill the varying coefficients of its parents
(:func:`.tensorial_physics.make_tphysics` ``coef_rows``) and emit row t + 1
through the three-parent register window (``emit_row``).  The state of a
narrow silo (2 or 4 channels x 2 rows x W) stays in the thread's L1 cache.
Chunks of rows only bound the memory of the per-row partials ``PR``.

:mod:`.tensorial_rows` is the row-parallel design for wide silos; both give
the same bits.  Programs are cached on the plan with its seed cleared (the seed is Philox
key word 0, a launch argument), as :mod:`.program` does for the q-model.
"""

import types

import taichi as ti

from grainstress.models.tensorial.plan import TPlan
from grainstress.backends.taichi.prims import real_type
from grainstress.backends.taichi.programs import CPU_GRAIN, CUDA_BLOCK, DESIGNS, ProgramCache, check_design  # noqa: F401
from grainstress.backends.taichi.programs import b_last as b_last_default  # realisation index last for the CUDA sweep only
from grainstress.models.tensorial.taichi.observe import make_tobserve, make_treduce
from grainstress.models.tensorial.taichi.physics import make_tphysics
from grainstress.models.tensorial.taichi.rows import make_trows
from grainstress.models.tensorial.taichi.spec import TSpec, tspec_of

nd = ti.types.ndarray


def make_tsweep(plan: TPlan, sp: TSpec, phys, observe_row, grain: int, b_last: bool = False):
    real = real_type(plan.precision)
    SD = 2 if b_last else 1
    H = sp.H
    outflow = plan.outflow
    cw = {n: sp.w(n) for n in sp.welford}
    out_ch = [cw[n] for n in ("out_t_left", "out_t_right", "out_x_left", "out_x_right")] if outflow else []

    @ti.func
    def one(S: ti.template(), CB: ti.template(), PR: ti.template(), PH: ti.template(), PHC: ti.template(),
            PC: ti.template(), RS: ti.template(), PP: ti.template(), FW: ti.template(), RC: ti.template(),
            DX: ti.template(), b, r, seed, t0, t1):
        calls = ti.i64(0)
        if t0 == 0:
            calls += phys.top(S, b, r, seed)
        for t in range(t0, t1):
            tt = t - t0
            observe_row(S, PR, PH, PHC, PC, RS, PP, FW, DX, b, r, t, tt)
            if t < H - 1:
                calls += phys.coef_rows(CB, b, r, t, seed)
                lt, rt, lx, rx = phys.emit_row(S, CB, b, t)
                if ti.static(outflow):
                    PR[b, tt, out_ch[0]] = lt
                    PR[b, tt, out_ch[1]] = rt
                    PR[b, tt, out_ch[2]] = lx
                    PR[b, tt, out_ch[3]] = rx
            else:
                if ti.static(outflow):
                    for k in ti.static(range(4)):
                        PR[b, tt, out_ch[k]] = 0.0
        RC[b] += calls

    @ti.kernel
    def sweep(S: nd(dtype=real, ndim=SD), CB: nd(dtype=real, ndim=SD), PR: nd(dtype=ti.f64, ndim=3),
              PH: nd(dtype=ti.f64, ndim=3), PHC: nd(dtype=ti.i32, ndim=4), PC: nd(dtype=ti.f64, ndim=3),
              RS: nd(dtype=ti.f64, ndim=4), PP: nd(dtype=ti.f64, ndim=3), FW: nd(dtype=ti.f64, ndim=4),
              RC: nd(dtype=ti.i64, ndim=1), DX: nd(dtype=ti.i32, ndim=2), nb: ti.i32, r0: ti.i64,
              seed: ti.u32, t0: ti.i32, t1: ti.i32, spread: ti.i32):
        ti.loop_config(block_dim=grain)
        for q in range(nb * spread):
            if q % spread == 0:
                b = q // spread
                one(S, CB, PR, PH, PHC, PC, RS, PP, FW, RC, DX, b, r0 + b, seed, t0, t1)

    return sweep


def tprogram(plan: TPlan, device: str, design: str = "sweep", b_last: bool | None = None) -> types.SimpleNamespace:
    """The compiled-on-first-call kernels of ``plan`` on ``device`` for ``design`` (cached, seed-free key).

    ``b_last``: the state layout (default :func:`b_last_default`; forced only to test the CUDA layout on a CPU).
    """
    check_design(design, "Taichi tensorial kernel design")
    b_last = b_last_default(device, design) if b_last is None else b_last
    return _CACHE.get(plan, device, design, b_last)


def _build(p: TPlan, device: str, design: str, b_last: bool) -> types.SimpleNamespace:
    sp = tspec_of(p)
    phys = make_tphysics(p, sp, b_last)
    obs = make_tobserve(p, sp, phys.s)
    red = make_treduce(p, sp)
    prog = types.SimpleNamespace(spec=sp, design=design, b_last=b_last, reduce_rows=red.reduce_rows,
                                 finish=red.finish)
    if design == "sweep":
        prog.sweep = make_tsweep(p, sp, phys, obs, CUDA_BLOCK if device == "cuda" else CPU_GRAIN, b_last)
    else:
        prog.top, prog.observe, prog.step = make_trows(p, sp, phys, obs, b_last)
    return prog


_CACHE = ProgramCache(_build)
