"""``grainstress compare`` on a 2+1-D tensorial results file: every exact comparison applies and passes.

The verdict is :mod:`grainstress.comparison`'s (Bonferroni at family-wise level 1e-3 per comparison,
errors from the spread between realisations), so a correct model fails by chance with probability
<= 1e-3 per comparison; one seed, fixed.
"""
import grainstress
from grainstress.models.registry import comparisons

from tests.conftest import make_scene


def test_every_exact_comparison_passes():
    s = make_scene(model={"kind": "three_leg_3d", "lattice": "triangular", "p": {"kind": "uniform", "p_max": 0.6}},
                   silo={"width": 20, "height": 9}, load={"grain_weight": 1.0, "overload": {"kind": "random", "A0": 0.5}},
                   observe={"depths": [5, 9], "correlation": {"max_lag": 6}, "response": {"depths": [5, 9]}},
                   ensemble={"realisations": 96, "seed": 4})
    got = comparisons(s.model.kind, grainstress.run(s))
    names = [c.name for c in got]
    assert names == ["profile <w>(d)", "radial response g_t(r, d=5)", "radial response g_t(r, d=9)",
                     "ring <sum r^2 g_t>(d)", "correlation C(r, d=5)", "correlation C(r, d=9)"], names
    for c in got:
        assert c.verdict().passed, c.summary()
