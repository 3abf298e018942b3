"""Scenes of the 2+1-D q-model tests (``model.kind = "q3d"``), built from dicts."""
import grainstress


def scene(width=8, height=8, lattice="square", q=None, boundary="periodic", precision="float64", realisations=64,
          batch=32, depths=None, response=True, corr=True, hist=True, overload=None, seed=7, backend="numpy"):
    """A small 2+1-D scene with the observables asked for at ``depths`` (default: 1, height/2, height)."""
    depths = depths or sorted({1, height // 2, height})
    observe = {"depths": depths, "profile": True}
    if hist:
        observe["histogram"] = {"bins": 16, "u_max": 4.0}
    if response:
        observe["response"] = {"depths": depths, "samples": 2}
    if corr:
        observe["correlation"] = {"max_lag": min(3, width // 2)}
    d = {"silo": {"width": width, "height": height, "boundary": boundary},
         "model": {"kind": "q3d", "lattice": lattice, "q": q or {"family": "uniform"}},
         "load": {"overload": overload or {"kind": "none"}},
         "ensemble": {"realisations": realisations, "seed": seed, "batch": batch},
         "observe": observe, "run": {"backend": backend, "precision": precision}}
    return grainstress.Scene.from_dict(d)
