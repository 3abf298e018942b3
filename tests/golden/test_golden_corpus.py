"""The golden corpus is bit-identical: every numeric dataset recorded in ``hashes.json`` before the
model-first redesign hashes the same now (see :mod:`tests.golden.corpus`).  Exact: a redesign that
moves code must not change one bit of any result, on any backend or precision."""
import json

import pytest

from tests.golden.corpus import CASES, HASHES, run_case

RECORDED = json.loads(HASHES.read_text())


@pytest.mark.parametrize("name", sorted(CASES))
def test_golden_case_is_bit_identical(name, tmp_path):
    want = RECORDED[name]
    got = run_case(name, tmp_path)
    changed = sorted(k for k in want if got.get(k) != want[k])
    assert not changed, f"{name}: datasets changed or missing: {changed}"
    assert len(want) >= 20   # a results file holds the merge tree and every observable
