"""Benchmark shapes: many narrow silos, and a few very wide ones (>= 10^6 columns)."""

SHAPES = {
    # size: {shape name: (silos, columns, rows)}
    "ci": {"narrow": (256, 32, 64), "wide": (1, 1 << 20, 4)},
    "cpu": {"narrow": (4096, 32, 256), "wide": (2, 1 << 20, 16)},
    "gpu": {"narrow": (131072, 64, 1024), "narrow32": (262144, 32, 1024), "medium": (4096, 1024, 1024),
            "wide": (4, 1 << 22, 512)},
}


def bench_scene(silos, columns, rows, precision, backend, device, q="uniform", legs=2, rng="philox4x32-10"):
    """The benchmark scene: q-model, N = 2, histogram of w/<w> at the bottom, nothing else."""
    import grainstress

    return grainstress.Scene.from_dict({
        "name": "bench", "silo": {"width": columns, "height": rows},
        "model": {"kind": "q", "legs": legs, "q": {"family": q}},
        "ensemble": {"realisations": silos, "seed": 1, "batch": silos},
        "observe": {"depths": [rows], "histogram": {"bins": 64, "u_max": 8.0}, "profile": False},
        "run": {"backend": backend, "device": device, "precision": precision, "rng": rng}})


# the 2+1-D q-model rows (benchmarks/layers.py): size -> {shape name: (silos, layer width W, rows)},
# W² grains per row; "layers" of the gpu size is the 1024 x 1024 x 1024 with 64 realisations
LAYER_SHAPES = {
    "ci": {"layers": (32, 16, 16)},
    "cpu": {"layers": (64, 64, 64)},
    "gpu": {"layers": (64, 1024, 1024), "layers256": (1024, 256, 256)},
}

# the tensorial rows of ``python -m benchmarks kernels`` (benchmarks/tensorial.py) run on these shapes
TENSORIAL_SHAPES = ("narrow", "narrow32", "wide")


def tensorial_scene(silos, columns, rows, precision, backend, device):
    """The tensorial benchmark scene: the random symmetric model (eq. ``RW``, η = c0²(1 + v), one uniform
    draw per grain, c0 = 0.5, σ = 0.2, tan ψ = 1), periodic, σzz (and σxz) histogram at the bottom only."""
    import grainstress

    return grainstress.Scene.from_dict({
        "name": "bench-tensorial", "silo": {"width": columns, "height": rows},
        "model": {"kind": "random_symmetric", "c0": 0.5, "sigma": 0.2, "tan_psi": 1.0},
        "ensemble": {"realisations": silos, "seed": 1, "batch": silos},
        "observe": {"depths": [rows], "histogram": {"bins": 64, "u_max": 8.0}, "profile": False},
        "run": {"backend": backend, "device": device, "precision": precision}})


def time_kernel(scene, silos: int, repeat: int):
    """(best wall time of ``kernel.run_batch(0, silos)`` over ``repeat`` runs, the kernel), after a warm-up
    batch of at most 64 realisations that compiles the kernels (cached on the plan)."""
    from grainstress.models.registry import make_kernel

    from .timing import best_of

    kernel = make_kernel(scene)
    kernel.run_batch(0, min(silos, 64))
    return best_of(lambda: kernel.run_batch(0, silos), repeat), kernel
