"""Sizes and magnitudes a scene may not have, refused at validation with the key and the limit.

The schema bounds each key on its own (``silo.width <= 2^26``, ``observe.histogram.bins <= 2^20``,
...); these checks bound their products, which the schema cannot see, so that a scene that
validates never fails inside a backend (an int32 index wrapping, an allocation of 2^64 bytes) and
never rounds its forces to zero:

* **index spaces.**  The compiled kernels (Taichi, Warp) index their buffers with 32-bit integers,
  so no buffer of a batch may hold 2^31 elements or more (:data:`INDEX_LIMIT`).  The largest are,
  per batch of ``cap`` realisations (one granule, 32, unless ``ensemble.batch`` is larger): the
  state, cap × channels × max(2, N) × width (channels: 2 with a response, N legs; at least 4 rows,
  the tensorial coefficient buffers); the per-realisation histogram counts, cap × 2 × depths ×
  (bins + 2); the response and pressure rows, cap × 2 × (response + pressure depths) × width; the
  correlation partials, cap × depths × (max_lag + 2); the per-depth accumulators,
  (cap / 32) × height × 16.  The NumPy reference is held to the same limits, so that a scene is
  valid on every backend or on none.
* **stored data.**  Unaveraged response samples are kept in memory and in the results file:
  samples × response depths × width <= 2^28 (2 GiB of float64), the limit ``observe.fields`` has.
* **memory.**  One granule's summary (every observable's count, mean and M2, or its counts) is
  merged, held in the merge tree (up to log2 of the granules of them) and written to the file:
  at most :data:`STATE_LIMIT` elements.  These limits are the same on every machine, so that Dask
  workers, which validate the scene again, agree with the client.
* **representable loads.**  Every non-zero load (``load.grain_weight`` and the overload's numbers)
  must lie in :func:`load_range` of ``run.precision``: from below, a weight times the smallest q
  (about eps, the lowest uniform draw) must stay a normal number in that precision, and its
  square, accumulated in float64 for the variances, a normal float64 (1e-300 in float64, or 1e-40
  in float32, would otherwise give all-zero profiles and histograms); from above, the largest
  weight one site can hold, width × height × |load|, must stay finite in that precision and its
  squares summed over every site in float64.  The model is linear in the load, so a scene outside
  the range can always be rescaled into it.
"""
from __future__ import annotations

import math
import struct

import numpy as np
from grainstress.models import registry

GRANULE = 32                 # realisations per granule (grainstress.observables.moments.GRANULE)
INDEX_LIMIT = (1 << 31) - 1  # elements of one buffer: the largest int32 index + 1
STORED_LIMIT = 1 << 28       # elements of the stored samples (as observe.fields)
STATE_LIMIT = 1 << 28        # elements of one granule's summary (2 GiB of float64)
DEPTH_ACCUMULATORS = 16      # per-depth accumulators per granule, an upper bound over the models


def limit_checks(s):
    """Problems (``key: message``) of scene ``s`` with its sizes and load magnitudes."""
    yield from _index_checks(s)
    yield from _stored_checks(s)
    yield from _load_checks(s)


def batch_capacity(s) -> int:
    """Realisations per batch that buffers are sized for: the explicit batch in whole granules (at
    least one, at most the run's), or one granule under ``batch = "auto"`` (auto-sizing stays within
    the budgets, far below the index limit)."""
    R = s.ensemble.realisations
    if s.ensemble.batch == "auto":
        return GRANULE
    most = -(-R // GRANULE) * GRANULE
    return min(max(GRANULE, s.ensemble.batch // GRANULE * GRANULE), most)


def _too_big(key: str, what: str, n: int, limit: int, hint: str) -> str:
    return (f"{key}: {what} = {n} elements, beyond the {limit} that "
            f"{'32-bit indices reach' if limit == INDEX_LIMIT else 'a run may hold'}; {hint}")


def _row_sites(s) -> int:
    """Sites of one row: ``silo.width`` columns, or W × W grains in a 2+1-D model's layer (its registry
    entry's ``layers``), so that the same bounds hold for both."""
    W = s.silo.width
    return W * W if registry.entry(s.model.kind).layers else W


def _index_checks(s):
    o, W, H = s.observe, _row_sites(s), s.silo.height
    cap = batch_capacity(s)
    batch_key = "ensemble.batch" if cap > GRANULE else None     # a batch above one granule is the user's choice
    channels = 2 if o.response is not None else 1
    legs = int(getattr(s.model, "legs", 3))          # the q-model's N; 3 for the models without legs
    rows = max(4, channels * max(2, legs))
    n = cap * rows * W
    if n > INDEX_LIMIT:
        most = INDEX_LIMIT // (cap * rows)
        yield _too_big(batch_key or "silo.width", f"state of a batch: {cap} realisations x {rows} rows x {W} sites",
                       n, INDEX_LIMIT, f"at most {most} sites per row with this batch" if most >= 2 else
                       "use a smaller ensemble.batch")
    nd = len(o.depths)
    if o.histogram is not None and nd:
        n = cap * 2 * nd * (o.histogram.bins + 2)
        if n > INDEX_LIMIT:
            yield _too_big("observe.histogram.bins", f"histogram counts of a batch: {cap} realisations x 2 x "
                           f"{nd} depths x ({o.histogram.bins} + 2) bins", n, INDEX_LIMIT,
                           f"at most {max(1, INDEX_LIMIT // (cap * 2 * nd) - 2)} bins at {nd} depths")
    rdepths = (len(o.response.depths) if o.response is not None else 0) + (nd if o.pressure else 0)
    if rdepths:
        n = cap * 2 * rdepths * W
        if n > INDEX_LIMIT:
            yield _too_big("observe.response.depths", f"response rows of a batch: {cap} realisations x 2 x "
                           f"{rdepths} depths x {W} sites", n, INDEX_LIMIT,
                           "fewer response (or pressure) depths or a narrower silo")
    if o.correlation is not None and nd:
        n = cap * nd * (o.correlation.max_lag + 2)
        if n > INDEX_LIMIT:
            yield _too_big("observe.correlation.max_lag", f"correlation partials of a batch: {cap} realisations x "
                           f"{nd} depths x ({o.correlation.max_lag} + 2) lags", n, INDEX_LIMIT,
                           "a smaller max_lag or fewer observe.depths")
    n = -(-cap // GRANULE) * H * DEPTH_ACCUMULATORS
    if n > INDEX_LIMIT:
        yield _too_big(batch_key or "silo.height", f"per-depth accumulators of a batch: {cap // GRANULE} granules x "
                       f"{H} depths x {DEPTH_ACCUMULATORS}", n, INDEX_LIMIT, "use a smaller ensemble.batch")


def _stored_checks(s):
    o, W, H = s.observe, _row_sites(s), s.silo.height
    r = o.response
    if r is not None and r.samples and r.depths:
        n = min(r.samples, s.ensemble.realisations) * len(r.depths) * W
        if n > STORED_LIMIT:
            yield _too_big("observe.response.samples", f"stored samples: {min(r.samples, s.ensemble.realisations)} "
                           f"x {len(r.depths)} depths x {W} sites", n, STORED_LIMIT,
                           "fewer samples or response depths")
    parts = summary_parts(W, H, len(o.depths), o.histogram.bins if o.histogram is not None else None,
                          len(r.depths) if r is not None else None,
                          o.correlation.max_lag if o.correlation is not None else None,
                          o.profile, o.pressure, o.outflow)
    total = sum(parts.values())
    if total > STATE_LIMIT:
        key = max(parts, key=parts.get)
        yield _too_big(key, "the summary of one granule (count, mean and M2 of every observable)", total,
                       STATE_LIMIT, f"{key} alone holds {parts[key]} of them")


def summary_parts(width: int, height: int, depths: int, bins: int | None, response_depths: int | None,
                  max_lag: int | None, profile: bool, pressure: bool, outflow: bool) -> dict[str, int]:
    """Elements of one granule's summary by the key that asks for them (an estimate that counts the
    tensorial shear and peaks alongside w; 3 arrays per moment: count, mean, M2).  ``None``: that
    observable is off.  The runner also sizes automatic batches by it
    (:func:`grainstress.runners.batching.auto_batch`)."""
    H = height
    return {
        "observe.profile": 3 * 2 * H if profile else 0,
        "observe.histogram.bins": depths * (bins + 2) * 4 if bins is not None else 0,
        "observe.response": 3 * 2 * (response_depths * width + 5 * H) if response_depths is not None else 0,
        "observe.correlation.max_lag": 3 * depths * (max_lag + 2) if max_lag is not None else 0,
        "observe.pressure": 3 * depths * width if pressure else 0,
        "observe.outflow": 3 * 2 * 2 * H if outflow else 0,
    }


def load_range(precision: str, width: int, height: int, realisations: int) -> tuple[float, float]:
    """(smallest, largest) non-zero |load| that ``precision`` represents without underflow or overflow
    for a ``width`` x ``height`` silo and ``realisations`` realisations (see the module docstring)."""
    p, f64 = np.finfo(np.dtype(precision)), np.finfo(np.float64)
    low = max(float(p.tiny) / float(p.eps), math.sqrt(float(f64.tiny) / float(f64.eps)))
    sites = float(width) * float(realisations)                # squares summed per depth, in float64
    high = min(float(p.max), math.sqrt(float(f64.max) / sites)) / (float(width) * float(height))
    return low, high


def _load_checks(s):
    low, high = load_range(s.run.precision, _row_sites(s), s.silo.height, s.ensemble.realisations)
    values = [("load.grain_weight", s.load.grain_weight)]
    values += [(f"load.overload.{k}", v) for k, v in s.load.overload.model_dump().items()
               if isinstance(v, float)]
    for key, v in values:
        kind = _magnitude(v)
        if kind == "zero":
            continue
        small = kind == "subnormal" or abs(v) < low
        if small or abs(v) > high:
            side = "below the smallest" if small else "above the largest"
            yield (f"{key}: |{v!r}| is {side} load that {s.run.precision} represents here, [{low:.3g}, {high:.3g}] "
                   f"(weights{' or their squares would underflow to zero' if small else ' would overflow'}); "
                   f"rescale the load, the model is linear in it")


def _magnitude(v: float) -> str:
    """"zero", "subnormal" or "normal", read from the bits of the float64: a process that has loaded Warp or
    Taichi may run with the CPU's denormals-are-zero flag set, under which a subnormal compares equal to 0.0
    (a subnormal load would then pass a comparison as if it were absent)."""
    bits = struct.unpack("<Q", struct.pack("<d", float(v)))[0] & ~(1 << 63)
    if bits == 0:
        return "zero"
    return "subnormal" if bits >> 52 == 0 else "normal"
