"""Large compressed datasets written in threads (grainstress.io.chunks) are what HDF5's own filters write.

The threads run HDF5's two filters themselves (byte shuffle, then deflate in zlib format) and put each
chunk in through the direct chunk write, so the test is exact: every chunk's bytes equal those of a
dataset of the same chunk shape written by HDF5's filters, and the values read back equal the array.
The results writer keeps a write-once array's chunks, so the final full write of a run with full fields
puts them in again without compressing them (counted), and the file still verifies its checksums.
"""
import io

import h5py
import numpy as np
import pytest

import grainstress
from grainstress.io import chunks, hdf5


def _chunk_bytes(d):
    return [d.id.read_direct_chunk(d.id.get_chunk_info(i).chunk_offset) for i in range(d.id.get_num_chunks())]


@pytest.mark.parametrize("dtype", ["float64", "float32"])
@pytest.mark.parametrize("threads", [1, 2])
def test_threaded_chunks_are_hdf5s_own_filters_bit_for_bit(dtype, threads, monkeypatch):
    monkeypatch.setattr(chunks, "PARALLEL_BYTES", 0)
    monkeypatch.setattr(chunks, "CHUNK_BYTES", 4096)
    rng = np.random.default_rng(3)
    # a field-like array: half the sites zero (the staggered lattice), ragged against the chunks
    a = np.where(rng.random((5, 37, 29)) < 0.5, 0.0, rng.exponential(size=(5, 37, 29))).astype(dtype)
    bio = io.BytesIO()
    with h5py.File(bio, "w") as f:
        d, stored = chunks.write(f, "x", a, threads=threads)
        assert stored is not None and d.chunks == chunks.chunk_shape(a.shape, a.itemsize, 4096)
        assert d.chunks != a.shape and a.shape[1] % d.chunks[1]          # edge chunks exist
        again, same = chunks.write(f, "y", a, stored=stored)
        assert same is stored
        ref = f.create_dataset("z", data=a, chunks=d.chunks, **chunks.compression(a.size))
        assert (d.compression, d.compression_opts, d.shuffle) == ("gzip", chunks.LEVEL, True)
        assert _chunk_bytes(d) == _chunk_bytes(ref) == _chunk_bytes(again)
    with h5py.File(io.BytesIO(bio.getvalue()), "r") as f:
        for name in "xyz":
            np.testing.assert_array_equal(f[name][()], a)


def test_chunk_shape_keeps_trailing_axes_whole_up_to_the_target():
    assert chunks.chunk_shape((64, 1024, 1024), 8, 1 << 20) == (1, 128, 1024)
    assert chunks.chunk_shape((3, 7), 8, 1 << 20) == (3, 7)
    assert chunks.chunk_shape((2, 5, 1 << 20), 8, 1 << 20) == (1, 1, 1 << 17)


def test_final_write_reuses_the_fields_chunks(scene_factory, tmp_path, monkeypatch):
    """Fields for the first 64 realisations arrive with the first batch of 64: the first full write
    compresses them, the final full write (the second batch) puts the same chunks in again."""
    monkeypatch.setattr(chunks, "PARALLEL_BYTES", 0)
    monkeypatch.setattr(chunks, "CHUNK_BYTES", 2048)
    calls = []
    real = chunks.write

    def spy(group, name, values, stored=None, threads=None):
        d, st = real(group, name, values, stored, threads)
        calls.append((name, stored is not None and st is stored))
        return d, st

    monkeypatch.setattr(chunks, "write", spy)
    s = scene_factory(silo={"width": 24, "height": 16}, ensemble={"realisations": 96, "seed": 5, "batch": 64},
                      observe={"depths": [8, 16], "fields": True, "response": {"depths": [8, 16], "samples": 3}})
    res = grainstress.run(s, tmp_path / "r.h5")
    for name in ("field_w", "field_g"):
        assert [reused for n, reused in calls if n == name] == [False, True], calls
    hdf5.read_raw(tmp_path / "r.h5", verify=True)                      # every checksum holds
    back = grainstress.open(tmp_path / "r.h5").dataset
    for name in ("field_w", "field_g", "response_samples"):
        np.testing.assert_array_equal(back[name].values, res.dataset[name].values, err_msg=name)
    with h5py.File(tmp_path / "r.h5", "r") as f:
        assert (f["field_w"].compression, f["field_w"].shuffle) == ("gzip", True)
