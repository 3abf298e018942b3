"""Hostile scene files: each is refused by ``grainstress run`` with exit status 2, one short message that
names the key (or the check that failed), no traceback, and nothing written.

Every case is an edit of a tiny valid scene (tests/hostile/helpers.py), run in-process through typer's
CliRunner; the exact messages are those of grainstress.scene (errors.py, parsing.py, limits.py).
"""
from __future__ import annotations

import pytest

from tests.hostile.helpers import TINY, assert_refused, cli


def edit(old: str, new: str) -> str:
    assert old in TINY, old
    return TINY.replace(old, new, 1)


def add(section: str, line: str) -> str:
    """TINY with ``line`` added to its [section] (a new section at the end if it has none)."""
    head = f"[{section}]\n"
    return TINY.replace(head, head + line + "\n", 1) if head in TINY else TINY + head + line + "\n"


def depths(n: int, height: int = 4000) -> str:
    return edit("height = 8", f"height = {height}").replace(
        "depths = [4, 8]", "depths = [" + ", ".join(str(d) for d in range(1, n + 1)) + "]", 1)


CASES = [
    # (id, scene text, what the message must name)
    # -- strict types: no string, boolean or float for an integer; no string or boolean for a number
    ("width-string", edit("width = 16", 'width = "16"'), "silo.width: must be an integer, got '16'"),
    ("width-bool", edit("width = 16", "width = true"), "silo.width: must be an integer, got True"),
    ("width-float", edit("width = 16", "width = 16.0"), "silo.width: must be an integer"),
    ("width-date", edit("width = 16", "width = 1979-05-27"), "silo.width: must be an integer"),
    ("height-bool", edit("height = 8", "height = true"), "silo.height: must be an integer, got True"),
    ("height-float", edit("height = 8", "height = 2.5"), "silo.height: must be an integer, got 2.5"),
    ("realisations-bool", edit("realisations = 96", "realisations = true"),
     "ensemble.realisations: must be an integer, got True"),
    ("realisations-string", edit("realisations = 96", 'realisations = "96"'), "ensemble.realisations"),
    ("grain-weight-string", add("load", 'grain_weight = "1.0"'), "load.grain_weight: must be a number, got '1.0'"),
    ("grain-weight-bool", add("load", "grain_weight = true"), "load.grain_weight: must be a number, got True"),
    ("grain-weight-nan", add("load", "grain_weight = nan"), "load.grain_weight: must be a finite number"),
    ("grain-weight-inf", add("load", "grain_weight = inf"), "load.grain_weight: must be a finite number"),
    ("grain-weight-negative", add("load", "grain_weight = -1.0"), "load.grain_weight: must be >= 0"),
    ("seed-negative", edit("seed = 3", "seed = -1"), "ensemble.seed: must be >= 0"),
    ("seed-33-bit", edit("seed = 3", "seed = 4294967296"), "ensemble.seed: must be <= 4294967295"),
    ("seed-float", edit("seed = 3", "seed = 1.5"), "ensemble.seed: must be an integer"),
    ("batch-bool", edit("batch = 32", "batch = true"), "ensemble.batch: must be 'auto' or an integer"),
    ("batch-word", edit("batch = 32", 'batch = "big"'), "ensemble.batch: must be 'auto' or an integer"),
    ("depths-string", edit("depths = [4, 8]", 'depths = "4"'), "observe.depths: must be a list"),
    ("depths-bool-entry", edit("depths = [4, 8]", "depths = [true]"), "observe.depths[0]: must be an integer"),
    ("depths-float-entry", edit("depths = [4, 8]", "depths = [4.5]"), "observe.depths[0]: must be an integer"),
    ("depths-zero", edit("depths = [4, 8]", "depths = [0]"), "observe.depths[0]: must be in [1, 8]"),
    ("profile-int", add("observe", "profile = 1"), "observe.profile: must be true or false"),
    ("outflow-string", add("observe", 'outflow = "yes"'), "observe.outflow: must be true or false"),
    ("histogram-number", edit("histogram = { bins = 8, u_max = 4.0 }", "histogram = 5"),
     "observe.histogram: must be a table"),
    ("u-max-zero", edit("u_max = 4.0", "u_max = 0.0"), "observe.histogram.u_max: must be > 0"),
    ("u-max-nan", edit("u_max = 4.0", "u_max = nan"), "observe.histogram.u_max: must be a finite number"),
    ("bins-string", edit("bins = 8", 'bins = "8"'), "observe.histogram.bins: must be an integer"),
    ("max-lag-too-big", edit("max_lag = 3", "max_lag = 100"), "observe.correlation.max_lag: must be <= width/2"),
    ("response-depth-past-height", edit("depths = [8], samples", "depths = [9], samples"),
     "observe.response.depths[0]: must be in [1, 8]"),
    ("response-source-negative", edit("samples = 2 }", "samples = 2, source = -1 }"),
     "observe.response.source: must be >= 0"),
    ("samples-too-many", edit("samples = 2", "samples = 5000"), "observe.response.samples: must be <= 1024"),
    ("precision-float16", edit('backend = "numpy"', 'backend = "numpy"\nprecision = "float16"'),
     "run.precision: must be one of"),
    ("backend-unknown", edit('backend = "numpy"', 'backend = "cuda9"'), "run.backend: must be one of"),
    ("rng-bool", add("run", "rng = true"), "run.rng"),
    ("boundary-number", add("silo", "boundary = 1"), "silo.boundary"),
    ("unknown-key", add("silo", "depth = 3"), "silo.depth: unknown key"),
    ("unknown-section", TINY + "[physics]\nx = 1\n", "physics: unknown key"),
    ("name-path", edit('name = "tiny"', 'name = "../../etc/evil"'), "name: must match"),
    ("name-number", edit('name = "tiny"', "name = 5"), "name: must be a string"),
    ("description-too-long", edit('name = "tiny"', 'name = "tiny"\ndescription = "' + "x" * 3000 + '"'),
     "description: must be at most 2000 characters"),
    # -- models
    ("model-kind-unknown", TINY + '[model]\nkind = "elastic"\n', "model: unknown 'kind' 'elastic'"),
    ("model-not-a-table", TINY.replace("[silo]", 'model = "q"\n[silo]'), "model: must be a table"),
    ("legs-bool", TINY + "[model]\nlegs = true\n", "model.legs: must be an integer"),
    ("legs-float", TINY + "[model]\nlegs = 2.0\n", "model.legs: must be an integer"),
    ("q-gamma-bool", TINY + '[model]\nq = { family = "power", gamma = true }\n', "model.q.gamma: must be a number"),
    ("q-gamma-string", TINY + '[model]\nq = { family = "power", gamma = "0.5" }\n', "model.q.gamma: must be a number"),
    ("q-family-unknown", TINY + '[model]\nq = { family = "gauss" }\n', "model.q: unknown 'family' 'gauss'"),
    ("three-leg-p-bool", TINY + '[model]\nkind = "three_leg"\np = true\n', "model.p"),
    ("three-leg-tan-psi-zero", TINY + '[model]\nkind = "three_leg"\np = 0.3\ntan_psi = 0.0\n',
     "model.tan_psi: must be > 0"),
    ("de-gennes-eta-string", TINY + '[model]\nkind = "de_gennes"\neta = "0.5"\n', "model.eta"),
    ("characteristics-delta-1", TINY.replace("correlation = { max_lag = 3 }\n", "") +
     '[model]\nkind = "characteristics"\nc0 = 1.0\ndelta = 1.0\n', "model.delta: must be < 1"),
    ("characteristics-c0-bool", TINY.replace("correlation = { max_lag = 3 }\n", "") +
     '[model]\nkind = "characteristics"\nc0 = true\ndelta = 0.1\n', "model.c0: must be a number"),
    ("pile-slope-90", TINY + "[pile]\nslope_deg = 90.0\n", "pile.slope_deg: must be < 90"),
    ("pile-slope-string", TINY + '[pile]\nslope_deg = "45"\n', "pile.slope_deg: must be a number"),
    # -- loads outside what the precision represents (no silent zeros)
    ("grain-weight-1e-300", add("load", "grain_weight = 1e-300"),
     ("load.grain_weight", "below the smallest load that float64 represents")),
    ("grain-weight-1e-150", add("load", "grain_weight = 1e-150"), ("load.grain_weight", "float64")),
    ("grain-weight-1e-40-float32", add("load", "grain_weight = 1e-40").replace(
        'backend = "numpy"', 'backend = "numpy"\nprecision = "float32"'),
     ("load.grain_weight", "below the smallest load that float32 represents")),
    ("grain-weight-1e-35-float32", add("load", "grain_weight = 1e-35").replace(
        'backend = "numpy"', 'backend = "numpy"\nprecision = "float32"'), ("load.grain_weight", "float32")),
    ("uniform-overload-subnormal", add("load", 'overload = { kind = "uniform", B0 = 1e-320 }'), "load.overload.B0"),
    ("point-overload-tiny", add("load", 'overload = { kind = "point", column = 3, magnitude = 1e-310 }'),
     "load.overload.magnitude"),
    ("random-overload-string", add("load", 'overload = { kind = "random", A0 = "1" }'),
     "load.overload.A0: must be a number"),
    ("point-overload-outside", add("load", 'overload = { kind = "point", column = 100 }'),
     "load.overload.column: must be in [0, 15]"),
    # -- sizes the kernels cannot index or a run cannot hold
    ("width-2^26", edit("width = 16", "width = 67108864"), ("silo.width", "32-bit indices")),
    ("width-2^27", edit("width = 16", "width = 134217728"), "silo.width: must be <= 67108864"),
    ("bins-x-depths", depths(4000).replace("bins = 8", "bins = 1048576"),
     ("observe.histogram.bins", "32-bit indices")),
    ("bins-2^21", edit("bins = 8", "bins = 2097152"), "observe.histogram.bins: must be <= 1048576"),
    ("batch-x-width", edit("batch = 32", "batch = 16777216").replace("realisations = 96",
                                                                     "realisations = 16777216").replace(
        "width = 16", "width = 4096"), ("ensemble.batch", "32-bit indices")),
    ("samples-x-width", edit("width = 16", "width = 1048576").replace("samples = 2", "samples = 1024").replace(
        "realisations = 96", "realisations = 2048").replace("max_lag = 3", "max_lag = 4"),
     ("observe.response.samples", "stored samples")),
    ("fields-too-big", add("observe", "fields = true").replace("width = 16", "width = 65536").replace(
        "height = 8", "height = 8192"), "observe.fields: storing full fields"),
    ("many-depths-out-of-range", edit("depths = [4, 8]", "depths = [" + "9, " * 20000 + "9]"),
     "observe.depths[0]: must be in [1, 8]"),
    # -- malformed files
    ("toml-unclosed", TINY + "[silo\n", "(toml): malformed TOML"),
    ("toml-duplicate-key", add("silo", "width = 8"), "(toml): malformed TOML"),
    ("toml-nested-arrays", TINY + "x = " + "[" * 30000 + "]" * 30000 + "\n", "(toml): tables or arrays nested"),
    ("toml-nested-tables", "x = " + "{a = " * 9000 + "1" + "}" * 9000 + "\n", "(toml): tables or arrays nested"),
    ("toml-nested-20", "x = " + "[" * 20 + "1" + "]" * 20 + "\n", ("x[0][0]", "nested more than 16 levels deep")),
    ("empty-file", "", "is required"),
    ("too-large", TINY + "# " + "x" * 70000 + "\n", "(file): "),
]
BINARY = [
    ("nul-bytes", b"\x00\x01\x02 binary", "(file): "),
    ("not-utf8", b"name = \"\xff\xfe\"\n", "is not UTF-8 text"),
    ("png-header", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "is not a text file"),
]


@pytest.mark.parametrize("text, names", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_hostile_scene_is_refused_naming_the_key(tmp_path, text, names):
    scene = tmp_path / "scene.toml"
    scene.write_text(text)
    result = cli("run", scene, "-o", tmp_path / "out.h5", "-q")
    assert_refused(result, 2, names, tmp_path, {"scene.toml"})


@pytest.mark.parametrize("data, names", [c[1:] for c in BINARY], ids=[c[0] for c in BINARY])
def test_binary_scene_file_is_refused(tmp_path, data, names):
    scene = tmp_path / "scene.toml"
    scene.write_bytes(data)
    result = cli("run", scene, "-o", tmp_path / "out.h5", "-q")
    assert_refused(result, 2, names, tmp_path, {"scene.toml"})


def test_missing_scene_file_and_unknown_builtin_are_refused(tmp_path):
    assert_refused(cli("run", tmp_path / "none.toml", "-q"), 2, "(file): no scene file", tmp_path, set())
    assert_refused(cli("run", "no-such-builtin", "-q", cwd=tmp_path), 2, "no built-in scene", tmp_path, set())


def test_a_folder_named_like_a_scene_is_refused(tmp_path):
    (tmp_path / "dir.toml").mkdir()
    assert_refused(cli("run", tmp_path / "dir.toml", "-q"), 2, "(file): no scene file", tmp_path, {"dir.toml"})


def test_an_integer_is_taken_for_a_number_and_stored_as_the_float():
    # pydantic's strict float accepts an int (and only then: never a bool or a string); the scene holds
    # the float, so `grain_weight = 2` and `grain_weight = 2.0` are one scene, with one hash
    import grainstress

    as_int = grainstress.Scene.from_toml_text(TINY + "[load]\ngrain_weight = 2\n")
    as_float = grainstress.Scene.from_toml_text(TINY + "[load]\ngrain_weight = 2.0\n")
    assert type(as_int.load.grain_weight) is float and as_int.load.grain_weight == 2.0
    assert as_int == as_float and hash(as_int) == hash(as_float) and as_int.to_toml() == as_float.to_toml()


def test_numpy_scalars_from_python_are_plain_numbers():
    # the Python API may hand in NumPy scalars (np.linspace, array sums): taken as the numbers they hold
    import numpy as np

    import grainstress

    s = grainstress.Scene.from_toml_text(TINY).replace(**{"silo.width": np.int64(32), "load.grain_weight": np.float32(0.5)})
    assert (s.silo.width, s.load.grain_weight) == (32, 0.5) and type(s.silo.width) is int
    with pytest.raises(grainstress.SceneError, match=r"silo.height: must be an integer, got True"):
        s.replace(**{"silo.height": np.bool_(True)})
