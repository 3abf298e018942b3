"""``run.backend = "auto"`` runs the characteristics network on Warp CUDA whenever a GPU is present, and on
the NumPy reference on a CPU (the model has no Taichi kernel, the fastest CPU backend elsewhere)."""
from grainstress.backends import select
from grainstress.models import registry
from tests.helpers.characteristics import cscene


def test_auto_picks_warp_cuda_when_a_gpu_is_present_and_numpy_on_the_cpu(monkeypatch):
    s = cscene(delta=0.1, restart_depth=2.0, run={"backend": "auto", "device": "auto"})
    monkeypatch.setattr(select, "cuda_present", lambda: True)
    assert registry.resolve(s) == ("warp", "cuda")
    monkeypatch.setattr(select, "cuda_present", lambda: False)
    assert registry.resolve(s) == ("numpy", "cpu")
