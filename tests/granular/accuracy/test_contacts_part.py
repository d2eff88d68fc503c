"""Part 5 of ``granular accuracy`` (the contact solvers): the exact methods agree with
the reference, the raw interior point does not and improves with its tolerance, skipped
methods are said so, bad input is refused before any solve."""

import argparse
import math

import numpy as np
import pytest

from granular import accuracy
from granular.accuracy.contacts import contact_packing, contact_solvers, raw_clarabel
from rigidity import solve_unilateral
from rigidity.exceptions import InvalidInputError

#: two KKT-exact answers (each relative residual <= 1e-12, the solvers' KKT test) of one
#: strictly convex QP (unique forces) differ by the residual times the conditioning of
#: the active sub-network solve; 1e3 x 1e-12 is a generous bound on these small packings
EXACT_AGREEMENT = 1e-9


@pytest.fixture(scope="module")
def rows():
    pytest.importorskip("hypothesis")      # the layered packings come from rigidity.testing
    return contact_solvers([40], [1e-2, 1e2], [1e-4, 1e-10])


def test_exact_methods_agree_and_raw_does_not(rows):
    by = {}
    for r in rows:
        by.setdefault(r.table, []).append(r)
    assert set(by) == {"I=0.01", "I=100"}
    for table, rs in by.items():
        exact = [r for r in rs if r.method != "clarabel raw"]
        assert sorted(r.method for r in exact) == ["active-set", "block", "ipm"]
        assert [r.method for r in exact if r.note == "reference"] == ["active-set"]
        for r in exact:
            assert r.extra["wrong_states"] == 0, (table, r)
            assert r.error <= EXACT_AGREEMENT and r.extra["relative_residual"] <= 1e-12
            assert r.time > 0 and r.repeats >= 1
        assert next(r for r in exact if r.method == "ipm").extra["ran"].startswith("ipm+")
        raw = sorted((r for r in rs if r.method == "clarabel raw"), key=lambda r: -r.param)
        assert [r.param for r in raw] == [1e-4, 1e-10]
        assert all(r.extra["status"] == "Solved" and r.error > 0 for r in raw)
        assert raw[1].error < raw[0].error            # a tighter tolerance, closer forces


def test_raw_row_is_the_raw_clarabel_answer():
    pytest.importorskip("hypothesis")
    net, eps, F = contact_packing(40)
    rows = contact_solvers([40], [1.0], [1e-6], active_set_max_bonds=0)
    raw = next(r for r in rows if r.method == "clarabel raw")
    lam = raw.extra["scale"]
    f = raw_clarabel(net, eps, F, lam, 1e-6)[0]
    ref = np.asarray(solve_unilateral(net, 1.0, eps, F, lam, method="block").forces)
    assert raw.extra["reference"] == "block"
    assert raw.error == pytest.approx(np.abs(f - ref).max() / np.abs(ref).max(), rel=1e-6)


def test_skipped_methods_and_reference_fallback():
    pytest.importorskip("hypothesis")
    rows = contact_solvers([40], [1.0], [1e-6], block_max_bonds=0, active_set_max_bonds=0)
    skipped = [r for r in rows if r.time is None]
    assert sorted(r.method for r in skipped) == ["active-set", "block"]
    assert all(r.note.startswith("skipped (> 0 contacts)") and r.repeats == 0 for r in skipped)
    ipm = next(r for r in rows if r.method == "ipm")
    assert ipm.note == "reference" and ipm.error == 0.0
    assert "Part 5" in accuracy.format_tables(rows)


@pytest.mark.parametrize("kw", [dict(sizes=[2]), dict(sizes=[]), dict(I_values=[0.0]),
                                dict(I_values=[math.inf]), dict(tolerances=[1.5]),
                                dict(tolerances=[])])
def test_bad_input_is_refused(kw, monkeypatch):
    import granular.accuracy.contacts as mod

    def no_solve(*a, **k):
        raise AssertionError("a packing was built before the input was checked")
    monkeypatch.setattr(mod, "contact_packing", no_solve)
    args = dict(sizes=[40], I_values=[1.0], tolerances=[1e-6]) | kw
    with pytest.raises(InvalidInputError):
        contact_solvers(args["sizes"], args["I_values"], args["tolerances"])


def test_without_hypothesis_the_part_says_it_was_skipped(monkeypatch):
    import sys
    monkeypatch.setitem(sys.modules, "hypothesis", None)     # import hypothesis -> ImportError
    (row,) = contact_solvers([40], [1.0], [1e-6])
    assert row.part == 5 and row.time is None and "hypothesis" in row.note
    assert "skipped" in accuracy.format_tables([row])


def test_command_line_names_the_part():
    p = accuracy.add_arguments(argparse.ArgumentParser())
    assert p.parse_args(["--parts", "contacts", "1"]).parts == [5, 1]
    assert p.parse_args([]).parts == [1, 2, 3, 4, 5] and not p.parse_args([]).large_contacts
    assert p.parse_args(["--large-contacts"]).large_contacts
    with pytest.raises(SystemExit):
        p.parse_args(["--parts", "6"])
    assert accuracy.DEFAULTS[5]["sizes"][-1] == 10_000 and accuracy.LARGE_CONTACTS == 100_000


def test_part_5_alone_is_drawn(rows, tmp_path):
    pytest.importorskip("matplotlib")
    path = accuracy.plot_pareto(accuracy.AccuracyReport(tuple(rows), {}, {}), tmp_path / "c.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
