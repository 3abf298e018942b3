"""Kernel factories, cached on the plan: everything a :class:`QKernel` launches.

A program (a namespace) holds the compiled-on-first-call kernels of one plan, one
device and one design.  The cache key is the plan with its seed cleared: the
seed is a launch argument (Philox key word 0), not a specialisation, so
scenes that differ only in their seed share compiled kernels.  Every other
plan constant is baked in through ``ti.static``.
"""
from __future__ import annotations

import types

from grainstress.backends.taichi.programs import CPU_GRAIN, CUDA_BLOCK, ProgramCache, b_last, check_design
from grainstress.models.q.plan import QPlan
from grainstress.backends.taichi.index import make_index
from grainstress.models.q.taichi import register
from grainstress.models.q.taichi.observe import make_observe
from grainstress.models.q.taichi.physics import make_physics
from grainstress.models.q.taichi.reduce import make_reduce
from grainstress.models.q.taichi.rows import make_rows
from grainstress.models.q.taichi.spec import Spec, spec_of
from grainstress.models.q.taichi.sweep import make_sweep
from grainstress.models.q.taichi.window import make_window, usable

DESIGNS = ("sweep", "rows", "reg")   # reg: the sweep with its row in registers (:mod:`.register`)


def program(plan: QPlan, device: str, design: str) -> types.SimpleNamespace:
    check_design(design, designs=DESIGNS)
    if design == "reg" and not register.usable(plan, spec_of(plan)):
        raise ValueError(f"Taichi design 'reg' needs a {plan.precision} row of at most "
                         f"{register.MAX_STATE[plan.precision]} values (W, or 2W with a response), "
                         f"2N <= W, N <= {register.MAX_LEGS} and no section 2.5 effect; this plan has "
                         f"W = {plan.width}, N = {plan.legs}, response {plan.response}")
    return _CACHE.get(plan, device, design)


def _build(plan: QPlan, device: str, design: str) -> types.SimpleNamespace:
    sp: Spec = spec_of(plan)
    ix = make_index(b_last(device, design), sp.CH, sp.N, sp.W)
    phys = make_physics(plan, sp, ix)
    obs = make_observe(plan, sp, ix)
    red = make_reduce(plan, sp, ix)
    prog = types.SimpleNamespace(spec=sp, ix=ix, design=design, device=device,
                                 reduce_rows=red.reduce_rows, finish=red.finish)
    grain = CUDA_BLOCK if device == "cuda" else CPU_GRAIN
    if design == "sweep":
        window = make_window(plan, sp, ix, phys) if usable(plan, sp) else None
        prog.windowed = window is not None
        prog.sweep = make_sweep(plan, sp, phys, obs, ix, grain, window)
    elif design == "reg":
        load, store, observed = register.make_row_io(plan, sp, ix)
        regs = types.SimpleNamespace(rows=register.make_register(plan, sp, phys), load=load, store=store,
                                     observed=observed)
        prog.windowed = True                # no leg amounts in memory
        prog.sweep = make_sweep(plan, sp, phys, obs, ix, grain, register=regs)
    else:
        prog.top, prog.row = make_rows(plan, sp, phys, obs, ix, fine=device == "cuda")
    return prog


_CACHE = ProgramCache(_build)
