"""The compiled bond check of the validation against its comparison-sort oracle."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from naive import bond_check

from rigidity._validation import _bond_check_kernel


@st.composite
def bond_lists(draw):
    n = draw(st.integers(0, 7))
    m = draw(st.integers(1, 25))
    lo, hi = (-1, n) if draw(st.booleans()) else (0, max(n - 1, 0))
    b = draw(st.lists(st.tuples(st.integers(lo, hi), st.integers(lo, hi)), min_size=m,
                      max_size=m))
    return n, np.array(b, dtype=np.int64).reshape(-1, 2)


@settings(max_examples=300, deadline=None)
@given(bond_lists(), st.booleans())
def test_bond_check_matches_oracle(case, merge):
    n, b = case
    keep = np.ones(b.shape[0], dtype=np.bool_)
    code, i, j = _bond_check_kernel(b, n, merge, keep)
    ocode, oi, oj, okeep = bond_check(b, n, merge)
    assert (code, i, j) == (ocode, oi, oj)
    if code == 4:
        assert np.array_equal(keep, okeep)


def test_bond_check_reports_smallest_duplicated_pair():
    # (1, 2) is duplicated before (0, 3) in index order; the smaller pair (0, 3) wins
    b = np.array([[1, 2], [2, 1], [3, 0], [4, 5], [0, 3]], dtype=np.int64)
    keep = np.ones(5, dtype=np.bool_)
    assert _bond_check_kernel(b, 6, False, keep) == (3, 2, 4)
