"""The invariants of a results file, checked whenever one is opened, resumed, plotted, compared or
verified (``grainstress verify OUT.h5``).

A file is refused, with a message naming what failed, unless:

* its stored scene (``scene_toml``) is a valid scene and ``scene_sha256`` is its hash, and the
  ``precision`` and ``seed`` attributes are the scene's;
* ``realisations_completed`` is an integer in [0, ensemble.realisations], a whole number of
  granules (32 realisations) unless the run is complete;
* the merge tree is a binary counter of exactly the granules completed (its blocks of 2^level
  granules add up to them, and its ``granules`` attribute says so);
* every count is non-negative, and every mean and M2 finite (but the response-peak estimators,
  undefined by construction where half of a response has no mass);
* every statistic has the shape the scene gives it, and equals, bit for bit, the merge of the
  stored merge tree (the file holds nothing that the tree it resumes from does not);
* stored samples and fields belong to completed realisations;
* every checksum matches (:mod:`grainstress.io.integrity`).

The invariants come first, since they say more about what is wrong than a checksum does; the
checksums then catch any alteration the invariants cannot see.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from grainstress.io.hdf5 import ResultsFileError, read_raw
from grainstress.io.provenance import scene_hash
from grainstress.observables.moments import GRANULE, MergeTree, Moments

# estimators that are undefined (NaN) by construction in some realisations: the response peaks
# divide by the mass of one half of the response, which vanishes once its rays wrap round the silo
MAY_BE_UNDEFINED = ("peak_",)


@dataclass
class Verified:
    """What :func:`verify` found: the file's scene, its completed realisations and how many checksums
    it verified (None: the file was written without checksums)."""

    path: Path
    scene: object
    completed: int
    checksums: int | None
    raw: dict

    def summary(self) -> str:
        sums = (f"{self.checksums} checksums verified" if self.checksums is not None
                else "no checksums stored (written before grainstress stored them): invariants only")
        return (f"{self.path}: OK: scene {self.scene.name!r}, {self.completed} of "
                f"{self.scene.ensemble.realisations} realisations, {sums}")


def verify(path: str | Path, planner=None) -> Verified:
    """Read ``path`` and check every invariant and checksum; a ResultsFileError names the first failure.
    ``planner``: :func:`grainstress.models.registry.plan_from_scene`, for the shape checks (io does
    not import the models; the runner passes it)."""
    path = Path(path)
    raw = read_raw(path)
    scene = check(raw, path, planner)
    return Verified(path, scene, raw["attrs"]["realisations_completed"], raw["checksums"], raw)


def check(raw: dict, path, planner=None) -> object:
    """The scene of the file read as ``raw`` (:func:`grainstress.io.hdf5.read_raw`), once every invariant
    and checksum holds; otherwise a ResultsFileError naming what failed.  Shapes are checked against
    the scene when ``planner`` (scene -> kernel plan) is given."""
    scene, done = _scene_and_count(raw, path)
    _check_tree_count(raw, path, done)
    problems = list(_value_problems(raw)) + list(_merge_problems(raw, done))
    if planner is not None:
        problems += list(_shape_problems(raw, planner(scene)))
    problems += list(_index_problems(raw, done))
    if not problems:
        problems = raw.get("checksum_problems") or []
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise ResultsFileError(f"{path}: {problems[0]}{more}; the file is corrupt or was altered")
    return scene


def _scene_and_count(raw: dict, path):
    from grainstress.scene import Scene, SceneError

    attrs = raw["attrs"]
    text = raw["scene_toml"]
    try:
        scene = Scene.from_toml_text(text)
    except SceneError as err:
        raise ResultsFileError(f"{path}: scene_toml: the stored scene is invalid ({err.problems[0]})") from None
    sha = attrs.get("scene_sha256")
    if sha is not None and sha != scene_hash(text):
        raise ResultsFileError(f"{path}: scene_sha256: is not the hash of the stored scene_toml; the file is "
                               f"corrupt or was altered")
    for key, want in (("precision", scene.run.precision), ("seed", scene.ensemble.seed)):
        if key in attrs and attrs[key] != want:
            raise ResultsFileError(f"{path}: {key}: the file says {attrs[key]!r}, its stored scene {want!r}")
    R = scene.ensemble.realisations
    done = attrs.get("realisations_completed")
    if not isinstance(done, int) or isinstance(done, bool):
        raise ResultsFileError(f"{path}: realisations_completed: must be an integer, got {done!r}")
    if not 0 <= done <= R:
        raise ResultsFileError(f"{path}: realisations_completed: must be in [0, {R}] (ensemble.realisations of "
                               f"its scene), got {done}")
    if done % GRANULE and done != R:
        raise ResultsFileError(f"{path}: {done} completed realisations is not a whole number of granules "
                               f"({GRANULE}); the file is inconsistent")
    return scene, done


def _check_tree_count(raw: dict, path, done: int) -> None:
    # the merge tree is a binary counter of the granules done: block sizes 2^level must add up to
    # them, or the file's count and its state disagree and continuing would count granules twice
    # (or never); a scene that observes nothing has neither state nor tree
    granules = -(-done // GRANULE)
    nodes = raw["tree_nodes"]
    held = sum(1 << level for level, _ in nodes)
    if (nodes or raw["state"]) and held != granules:
        raise ResultsFileError(
            f"{path}: its merge tree holds {held} granules but the file records {done} completed realisations "
            f"({granules} granules); the file is inconsistent and cannot be resumed (rerun with --overwrite)")
    stated = raw.get("tree_granules")
    if stated is not None and stated != granules:
        raise ResultsFileError(f"{path}: merge_tree: its 'granules' attribute ({stated!r}) disagrees with the "
                               f"{done} completed realisations ({granules} granules)")


def _bad_values(where: str, v):
    if isinstance(v, Moments):
        if (np.asarray(v.n) < 0).any():
            yield f"{where}: negative counts"
        if not where.split("/")[-1].startswith(MAY_BE_UNDEFINED) and not (
                np.isfinite(v.mean).all() and np.isfinite(v.m2).all()):
            yield f"{where}: non-finite means or M2 (NaN or infinity)"
    elif (np.asarray(v) < 0).any():
        yield f"{where}: negative counts"


def _value_problems(raw: dict):
    for key, v in raw["state"].items():
        yield from _bad_values(key, v)
    for i, (_, node) in enumerate(raw["tree_nodes"]):
        for key, v in node.items():
            yield from (f"{p} (merge-tree node {i})" for p in _bad_values(f"merge_tree/{key}", v))


def _shape_problems(raw: dict, plan):
    from grainstress.observables.layout import COUNT_DIMS, MOMENT_DIMS, coords

    sizes = {k: len(v) for k, v in coords(plan).items()}
    sizes["hist_bin_ext"] = plan.hist_bins + 2
    for key, v in raw["state"].items():
        dims = MOMENT_DIMS.get(key) or COUNT_DIMS.get(key)
        if dims is None or not all(d in sizes for d in dims):
            continue
        want = tuple(sizes[d] for d in dims)
        got = np.shape(v.mean if isinstance(v, Moments) else v)
        if got != want:
            yield f"{key}: shape {got}, but its stored scene gives {want} ({', '.join(dims)})"


def _same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")


def _merge_problems(raw: dict, done: int):
    nodes = raw["tree_nodes"]
    if not nodes:
        return
    merged = MergeTree(nodes, -(-done // GRANULE)).result()
    for key, v in raw["state"].items():
        m = merged.get(key)
        ok = m is not None and (
            _same(np.broadcast_to(m.n, m.mean.shape), v.n) and _same(m.mean, v.mean) and _same(m.m2, v.m2)
            if isinstance(v, Moments) else _same(m, v))
        if not ok:
            yield f"{key}: the stored statistics are not the merge of the stored merge tree"


def _index_problems(raw: dict, done: int):
    for what, idx in (("response_samples", raw["samples"]), ("field_w", raw["fields"])):
        bad = [r for r in idx if not 0 <= r < done]
        if bad:
            yield f"{what}: realisation {bad[0]} is not among the {done} completed"
