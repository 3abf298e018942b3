"""Hostile command lines: bad options, output paths that would destroy a results file, overrides into
values, and unreachable schedulers.  Each exits with its status (2: refused input; 1: a failed check or
write), prints one short line naming the option, key or check, no traceback, and leaves no stray file
(an existing results file keeps its bytes)."""
from __future__ import annotations

import http.server
import threading

import pytest

from grainstress.runners import distributed
from tests.hostile.helpers import TINY, assert_refused, cli


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """A complete results file of the tiny scene, written once (copied by the tests that alter it)."""
    folder = tmp_path_factory.mktemp("clean")
    (folder / "tiny.toml").write_text(TINY)
    r = cli("run", folder / "tiny.toml", "-o", folder / "r.h5", "-q")
    assert r.exit_code == 0, r.output
    return folder / "r.h5"


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


RUN_CASES = [
    # (id, extra arguments of 'run SCENE', exit status, what the message names)
    ("out-png", ["-o", "res.png"], 2, "-o/--out: must be a file name ending in .h5"),
    ("out-no-suffix", ["-o", "res"], 2, "-o/--out: must be a file name ending in .h5"),
    ("out-hdf5-suffix", ["-o", "res.hdf5"], 2, "-o/--out"),
    ("out-missing-folder", ["-o", "no/such/dir/r.h5"], 2, "does not exist"),
    ("set-into-a-value", ["--set", "silo.width.x=1"], 2, "silo.width holds a value"),
    ("set-empty-part", ["--set", "silo..width=3"], 2, "not a scene key"),
    ("set-empty-key", ["--set", "=3"], 2, "not a scene key"),
    ("set-no-equals", ["--set", "novalue"], 2, "--set: expected key=value"),
    ("set-word-for-int", ["--set", "silo.width=abc"], 2, "silo.width: must be an integer, got 'abc'"),
    ("set-bool-for-int", ["--set", "silo.width=true"], 2, "silo.width: must be an integer, got True"),
    ("set-string-for-float", ["--set", 'load.grain_weight="2"'], 2, "load.grain_weight: must be a number"),
    ("set-underflow", ["--set", "load.grain_weight=1e-300"], 2, "load.grain_weight"),
    ("set-nan", ["--set", "load.grain_weight=nan"], 2, "load.grain_weight: must be a finite number"),
    ("set-deep-value", ["--set", "silo.width=" + "[" * 5000 + "]" * 5000], 2, "--set silo.width"),
    ("set-unknown-section", ["--set", "physics.g=9.8"], 2, "physics: unknown key"),
    ("set-precision", ["--set", "run.precision=float16"], 2, "run.precision: must be one of"),
    ("set-width-2^26", ["--set", "silo.width=67108864"], 2, "silo.width"),
    ("workers-zero", ["--workers", "0"], 2, "--workers"),
    ("workers-word", ["--workers", "many"], 2, "--workers"),
    ("scheduler-garbage", ["--scheduler", "not an address"], 2, "--scheduler not an address"),
    ("scheduler-closed-port", ["--scheduler", "tcp://127.0.0.1:9"], 2, "--scheduler tcp://127.0.0.1:9"),
    ("unknown-option", ["--frobnicate"], 2, "--frobnicate"),
]


@pytest.mark.parametrize("args, code, names", [c[1:] for c in RUN_CASES], ids=[c[0] for c in RUN_CASES])
def test_hostile_run_arguments_are_refused(tmp_path, scene, args, code, names):
    out = [] if "-o" in args else ["-o", tmp_path / "r.h5"]
    result = cli("run", scene, *out, "-q", *args, cwd=tmp_path)
    assert_refused(result, code, names, tmp_path, {"tiny.toml"})


def test_out_that_is_a_folder_is_refused(tmp_path, scene):
    (tmp_path / "dir.h5").mkdir()
    assert_refused(cli("run", scene, "-o", tmp_path / "dir.h5", "-q"), 2, "-o/--out", tmp_path,
                   {"tiny.toml", "dir.h5"})


def test_out_under_a_file_is_refused(tmp_path, scene):
    (tmp_path / "blocker").write_text("")
    assert_refused(cli("run", scene, "-o", tmp_path / "blocker" / "r.h5", "-q"), 2, "is not a folder", tmp_path,
                   {"tiny.toml", "blocker"})


def test_existing_results_are_kept_without_resume_or_overwrite(tmp_path, scene, results):
    out = tmp_path / "r.h5"
    out.write_bytes(results.read_bytes())
    assert_refused(cli("run", scene, "-o", out, "-q"), 2, ("exists", "--resume", "--overwrite"), tmp_path,
                   {"tiny.toml", "r.h5"})
    assert out.read_bytes() == results.read_bytes()


def test_resume_with_another_scene_is_refused(tmp_path, scene, results):
    out = tmp_path / "r.h5"
    out.write_bytes(results.read_bytes())
    result = cli("run", scene, "-o", out, "-q", "--resume", "--set", "ensemble.seed=4")
    assert_refused(result, 2, "holds another scene", tmp_path, {"tiny.toml", "r.h5"})
    assert out.read_bytes() == results.read_bytes()


FIGURE_CASES = [
    # (id, command, -o value (relative to the test folder), what the message names)
    ("plot-over-h5-name", "plot", "other.h5", "-o/--out"),
    ("plot-over-results-itself", "plot", "r.h5", "-o/--out"),
    ("plot-over-results-named-png", "plot", "copy.png", "holds HDF5"),
    ("plot-unknown-format", "plot", "fig.xyz", "cannot write the figure"),
    ("plot-under-a-file", "plot", "blocker/fig.png", "cannot write the figure"),
    ("compare-over-results", "compare", "r.h5", "-o/--out"),
    ("compare-over-results-named-png", "compare", "copy.png", "holds HDF5"),
    ("compare-under-a-file", "compare", "blocker/fig.png", "cannot write the figure"),
]


@pytest.mark.parametrize("command, target, names", [c[1:] for c in FIGURE_CASES], ids=[c[0] for c in FIGURE_CASES])
def test_figures_are_never_written_over_results(tmp_path, results, command, target, names):
    out = tmp_path / "r.h5"
    out.write_bytes(results.read_bytes())
    (tmp_path / "copy.png").write_bytes(results.read_bytes())     # a results file with a figure's name
    (tmp_path / "blocker").write_text("")
    result = cli(command, out, "-o", tmp_path / target)
    code = 1 if "cannot write" in names else 2
    assert_refused(result, code, names, tmp_path, {"r.h5", "copy.png", "blocker"})
    assert out.read_bytes() == results.read_bytes() == (tmp_path / "copy.png").read_bytes()


READ_CASES = [
    # (id, command, what the file is, exit status, what the message names)
    ("plot-missing", "plot", None, 2, "no results file"),
    ("compare-missing", "compare", None, 2, "no results file"),
    ("verify-missing", "verify", None, 1, "no results file"),
    ("plot-text-file", "plot", b"not hdf5 at all", 2, "not a readable HDF5 file"),
    ("verify-text-file", "verify", b"not hdf5 at all", 1, "not a readable HDF5 file"),
    ("compare-empty-file", "compare", b"", 2, "not a readable HDF5 file"),
    ("verify-empty-file", "verify", b"", 1, "not a readable HDF5 file"),
]


@pytest.mark.parametrize("command, data, code, names", [c[1:] for c in READ_CASES], ids=[c[0] for c in READ_CASES])
def test_unreadable_results_are_refused(tmp_path, command, data, code, names):
    path = tmp_path / "r.h5"
    if data is not None:
        path.write_bytes(data)
    assert_refused(cli(command, path), code, names, tmp_path, {"r.h5"} if data is not None else set())


def test_a_foreign_hdf5_file_is_refused(tmp_path):
    import h5py

    with h5py.File(tmp_path / "f.h5", "w") as f:
        f["x"] = 1
    for command, code in (("verify", 1), ("plot", 2), ("compare", 2)):
        assert_refused(cli(command, tmp_path / "f.h5"), code, "not a grainstress results file", tmp_path, {"f.h5"})


def test_verify_passes_a_clean_file(tmp_path, results):
    r = cli("verify", results)
    assert r.exit_code == 0 and "OK" in r.output and "checksums verified" in r.output, r.output


def test_a_server_that_does_not_speak_dask_is_refused_quickly(tmp_path, scene, monkeypatch):
    # an HTTP server never answers Dask's handshake; the probe gives up after PROBE_TIMEOUT_S (2 s here)
    server = http.server.HTTPServer(("127.0.0.1", 0), http.server.BaseHTTPRequestHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    monkeypatch.setattr(distributed, "PROBE_TIMEOUT_S", 2)
    monkeypatch.setattr(distributed.probe_scheduler, "__defaults__", (None, 2))
    try:
        address = f"tcp://127.0.0.1:{server.server_port}"
        result = cli("run", scene, "-o", tmp_path / "r.h5", "-q", "--scheduler", address)
    finally:
        server.shutdown()
    assert_refused(result, 2, f"--scheduler {address}: no Dask scheduler answers", tmp_path, {"tiny.toml"})
