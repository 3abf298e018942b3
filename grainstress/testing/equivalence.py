"""Backend equivalence: run one scene on several backends and compare every observable.

A mismatch names the variable, the largest difference and where it occurred:

>>> import numpy as np, xarray as xr
>>> a = xr.Dataset({"v": (("depth",), np.array([1.0, 2.0, 3.0]))}, coords={"depth": [1, 2, 3]})
>>> b = a.copy(deep=True); b["v"][1] = 2.5
>>> print(compare_datasets(a, b, rtol=1e-12, atol=0.0)[0])
v: max |diff| = 0.5 (rel 0.25) at depth=2: 2.0 vs 2.5
"""
from __future__ import annotations

import numpy as np
import xarray as xr

# Variables that are bookkeeping, not observables
SKIP = {"scene_toml"}


def compare_datasets(ref: xr.Dataset, other: xr.Dataset, rtol: float, atol: float,
                     rtol_by_var: dict[str, float] | None = None,
                     atol_by_var: dict[str, float] | None = None) -> list[str]:
    """Problems found comparing ``other`` against ``ref`` (empty when they agree).

    Element-wise criterion |a - b| <= atol + rtol·|a| (per-variable overrides
    in ``rtol_by_var``/``atol_by_var``, matched by exact name or by prefix).
    """
    problems = []
    names = sorted(set(ref.data_vars) - SKIP)
    missing = sorted(set(names) - set(other.data_vars))
    if missing:
        problems.append(f"missing in other: {missing}")
    for name in names:
        if name in missing:
            continue
        a, b = ref[name], other[name]
        if a.shape != b.shape:
            problems.append(f"{name}: shape {a.shape} vs {b.shape}")
            continue
        rt = _lookup(rtol_by_var, name, rtol)
        at = _lookup(atol_by_var, name, atol)
        av = np.asarray(a.values, dtype=np.float64)
        bv = np.asarray(b.values, dtype=np.float64)
        both_nan = np.isnan(av) & np.isnan(bv)
        diff = np.where(both_nan, 0.0, np.abs(av - bv))
        diff = np.where(np.isnan(diff), np.inf, diff)
        bad = diff > at + rt * np.abs(np.nan_to_num(av))
        if bad.any():
            excess = np.where(bad, diff, -1.0)
            i = np.unravel_index(int(np.argmax(excess)), av.shape)
            where = ", ".join(f"{d}={a[d].values[j] if d in a.coords else j}" for d, j in zip(a.dims, i))
            rel = diff[i] / abs(av[i]) if av[i] != 0 else np.inf
            problems.append(f"{name}: max |diff| = {diff[i]:.3g} (rel {rel:.3g}) at {where}: "
                            f"{float(av[i])!r} vs {float(bv[i])!r}")
    return problems


def _lookup(table, name, default):
    if not table:
        return default
    if name in table:
        return table[name]
    for prefix, v in table.items():
        if name.startswith(prefix):
            return v
    return default


def assert_equivalent(ref: xr.Dataset, other: xr.Dataset, rtol: float, atol: float = 0.0, **kw) -> None:
    problems = compare_datasets(ref, other, rtol, atol, **kw)
    if problems:
        raise AssertionError("backends differ:\n  " + "\n  ".join(problems))
