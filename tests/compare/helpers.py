"""Shared helpers of the compare tests: run a scene, find comparisons, tamper with results."""
from __future__ import annotations

import dataclasses

import numpy as np

import grainstress
from grainstress.compare import comparisons
from grainstress.observables.moments import Moments


def run(scene: dict):
    return grainstress.run(grainstress.Scene.from_dict(scene))


def by_name(res) -> dict:
    return {c.name: c for c in comparisons(res)}


def verdicts(res) -> dict:
    """{comparison name: True / False / None (not checked)}."""
    return {name: c.verdict().passed for name, c in by_name(res).items()}


def scaled(res, key: str, factor: float):
    """``res`` with the mean of observable ``key`` multiplied by ``factor`` (a tampered result)."""
    m = res.state[key]
    return dataclasses.replace(res, state={**res.state, key: Moments(m.n, m.mean * factor, m.m2)})


def with_plan(res, **changes):
    """``res`` read as if its plan had ``changes`` (the theory of another scene)."""
    return dataclasses.replace(res, plan=dataclasses.replace(res.plan, **changes))


def assert_all_pass(res, expect: set[str]) -> dict:
    """Every comparison of ``res`` passes, and those named in ``expect`` are among them."""
    comps = by_name(res)
    assert expect <= set(comps), sorted(comps)
    failed = {k: c.summary() for k, c in comps.items() if c.verdict().passed is not True}
    assert not failed, failed
    return comps
