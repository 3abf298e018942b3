"""grainstress: stress propagation and force fluctuations in granular packings.

Models of Claudin, Bouchaud, Cates & Wittmer (1998): the scalar q-model and
its variants, the tensorial models and the generalised de Gennes equations,
with kernels on NumPy (reference), NVIDIA Warp and Taichi.

>>> import grainstress
>>> scene = grainstress.Scene.from_dict({"silo": {"width": 8, "height": 4},
...     "ensemble": {"realisations": 4}, "run": {"backend": "numpy"}})
>>> res = grainstress.run(scene, **{"ensemble.seed": 7})
>>> res.dataset.profile_mean.values.tolist()
[1.0, 2.0, 3.0, 4.0]
"""
from grainstress.version import __version__
from grainstress.scene import Scene, SceneError
from grainstress.runners.ensemble import open_results as open
from grainstress.runners.ensemble import run
from grainstress.runners.sweep import sweep

__all__ = ["Scene", "SceneError", "run", "open", "sweep", "__version__"]
