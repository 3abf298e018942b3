"""Where the 2+1-D q-model's Warp time goes: the thread geometry and the cost of its random numbers.

``python -m benchmarks.q3d_probe [--size gpu] [--out DIR]`` times ``kernel.run_batch`` of the
benchmark scene of :mod:`benchmarks.layers` (square lattice, N = 4, histogram at the bottom) for

* the q family: ``uniform`` (four Philox draws and four logarithms per grain, the benchmark's),
  ``bounded`` (q_max = 0.5: the same draws), ``binary`` (one draw, no logarithm) and ``fixed`` (no
  draw at all: the kernel's memory and arithmetic without its random numbers), and uniform q with
  ``run.rng = "philox4x32-7"`` (seven Philox rounds instead of ten);
* the thread geometry: Philox blocks per strip (``Q3Kernel.strip_calls``: a thread's strip is
  ``strip_calls`` x K columns) and lines per thread (``Q3Kernel.segment``);
* each family again with ``Q3Kernel.prefetch`` (the next line's parents loaded while this line splits).

Each rate is G site-updates/s (grains per second), best of ``--repeat`` after a warm-up batch, so
the ratios within one run say what the draws cost and whether a narrower strip (better coalesced
loads: neighbouring threads own neighbouring strips) helps.  Results: ``q3d_probe.md`` and
``.json`` in ``--out``.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

SIZES = {"ci": (8, 16, 8), "cpu": (16, 64, 32), "gpu": (64, 1024, 256)}      # silos, width, rows (gpu: the
# benchmark layer of 64 x 1024^2 with 256 rows, so that about 20 cases fit in one device call)
FAMILIES = {"uniform": {"family": "uniform"}, "bounded": {"family": "bounded", "q_max": 0.5},
            "binary": {"family": "binary"}, "fixed": {"family": "fixed"},
            "spacings": {"family": "uniform", "sampler": "spacings"}}   # uniform q from N - 1 sorted uniforms
# (strip_calls, segment): the kernel's default first (None: models/q3d/warp/spec.py's STRIP_CALLS of the
# precision, 16 lines per thread), then explicit strips of 8 to 1 Philox blocks and other segments
GEOMETRIES = ((None, 16), (8, 16), (4, 16), (2, 16), (1, 16), (None, 32), (None, 8))


def scene(silos, width, rows, precision, device, q, rng="philox4x32-10"):
    import grainstress

    return grainstress.Scene.from_dict({
        "name": "probe-q3d", "silo": {"width": width, "height": rows},
        "model": {"kind": "q3d", "lattice": "square", "q": q},
        "ensemble": {"realisations": silos, "seed": 1, "batch": silos},
        "observe": {"depths": [rows], "histogram": {"bins": 64, "u_max": 8.0}, "profile": False},
        "run": {"backend": "warp", "device": device, "precision": precision, "rng": rng}})


def rate(sc, silos, width, rows, repeat, strip_calls, segment, prefetch=False):
    from grainstress.models.q3d.warp.kernel import Q3Kernel

    from .shapes import time_kernel

    saved = Q3Kernel.strip_calls, Q3Kernel.segment, Q3Kernel.prefetch
    Q3Kernel.strip_calls, Q3Kernel.segment, Q3Kernel.prefetch = strip_calls, segment, prefetch
    try:
        best, _ = time_kernel(sc, silos, repeat)
    finally:
        Q3Kernel.strip_calls, Q3Kernel.segment, Q3Kernel.prefetch = saved
    return silos * width * width * rows / best / 1e9


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.q3d_probe", description=__doc__.splitlines()[0])
    ap.add_argument("--size", choices=sorted(SIZES), default="gpu")
    ap.add_argument("--device", default=None, help="warp device (default: cuda if present, else cpu)")
    ap.add_argument("--precisions", default="float32,float64")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", required=True)
    ap.add_argument("--families-only", action="store_true",
                    help="only the q families and Philox-7 at the default geometry (no strip/segment scan)")
    ap.add_argument("--no-prefetch", action="store_true", help="leave out the Q3Kernel.prefetch rows")
    ap.add_argument("--only-family", default=None, choices=sorted(FAMILIES),
                    help="with --families-only: this family alone (a profiler's run)")
    a = ap.parse_args(argv)
    from grainstress.backends.select import cuda_present

    device = a.device or ("cuda" if cuda_present() else "cpu")
    silos, width, rows = SIZES[a.size]
    out, rows_out = Path(a.out), []
    out.mkdir(parents=True, exist_ok=True)

    def record(precision, family, strip_calls, segment, rng="philox4x32-10", prefetch=False):
        t0 = time.perf_counter()
        try:
            g = rate(scene(silos, width, rows, precision, device, FAMILIES[family], rng), silos, width, rows,
                     a.repeat, strip_calls, segment, prefetch)
            err = None
        except Exception as e:  # a geometry that does not apply here is reported, not fatal
            g, err = None, f"{type(e).__name__}: {e}"
        r = dict(precision=precision, family=family, rng=rng, strip_calls=strip_calls, segment=segment, rate=g,
                 error=err, seconds=time.perf_counter() - t0, prefetch=prefetch)
        rows_out.append(r)
        print(f"{precision} {family:8s} {rng} strip_calls={strip_calls or 'default'} segment={segment:3d} "
              f"{'prefetch ' if prefetch else ''} "
              + (f"{g:9.3f} G/s" if g is not None else err), flush=True)
        (out / "q3d_probe.json").write_text(json.dumps(dict(device=device, size=a.size, rows=rows_out), indent=1))

    for precision in a.precisions.split(","):
        for family in [a.only_family] if a.only_family else FAMILIES:   # the draws' cost, at the default geometry
            record(precision, family, *GEOMETRIES[0])
            if not a.no_prefetch:                    # the next line's parents loaded during this line's work
                record(precision, family, *GEOMETRIES[0], prefetch=True)
        if not a.only_family:
            record(precision, "uniform", *GEOMETRIES[0], rng="philox4x32-7")
        for geometry in () if a.families_only else GEOMETRIES[1:]:   # the geometry, on the benchmark's family
            record(precision, "uniform", *geometry)
    lines = [f"# 2+1-D q-model, Warp {device}, {silos} x {width}^2 x {rows} (G site-updates/s)", "",
             "| precision | q | rng | strip_calls | segment | prefetch | rate |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    lines += [f"| {r['precision']} | {r['family']} | {r['rng']} | {r['strip_calls'] or 'default'} | {r['segment']} | "
              f"{'yes' if r['prefetch'] else 'no'} | "
              + (f"{r['rate']:.2f}" if r["rate"] is not None else r["error"]) + " |" for r in rows_out]
    (out / "q3d_probe.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
