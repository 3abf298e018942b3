"""kill -9 loses at most the batch in flight; --resume ends with the same bits."""
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

import grainstress

SCENE = """
name = "killme"
[silo]
width = 256
height = 256
[ensemble]
realisations = 384
seed = 9
batch = 32
[observe]
depths = [64, 256]
histogram = { bins = 20, u_max = 5.0 }
response = { depths = [256], samples = 2 }
correlation = { max_lag = 4 }
[run]
backend = "numpy"
"""


def completed(path):
    try:
        with h5py.File(path, "r") as f:
            return int(f.attrs["realisations_completed"])
    except (OSError, KeyError):
        return 0


def test_resume_after_sigkill_equals_uninterrupted_run(tmp_path):
    scene_file = tmp_path / "killme.toml"
    scene_file.write_text(SCENE)
    out = tmp_path / "part.h5"
    cmd = [sys.executable, "-m", "grainstress", "run", str(scene_file), "-o", str(out), "-q"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while completed(out) < 64 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert proc.poll() is None, "the run finished before it could be killed; make the scene bigger"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done = completed(out)
    assert 64 <= done < 384 and done % 32 == 0
    r = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    resumed = grainstress.open(out).dataset
    full = grainstress.run(grainstress.Scene.from_toml_text(SCENE)).dataset
    assert resumed.attrs["realisations_completed"] == 384
    for name in full.data_vars:
        np.testing.assert_array_equal(resumed[name].values, full[name].values, err_msg=name)
