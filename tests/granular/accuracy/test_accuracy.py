"""``granular accuracy``: structure and internal consistency of the quick run
(no hard-coded outputs: every check compares two computations or a bound)."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from granular import accuracy
from granular.accuracy.precision import _lndy_error
from granular.accuracy.runner import (
    numerical_ranks,
    overconstrained_solvers,
    precision_modes,
    rank_methods,
    run_accuracy,
    samples_per_point,
    sparse_qr_rank,
)
from granular.accuracy.sampling import _one_sample
from granular.study.cli import main as cli_main
from rigidity.exceptions import InvalidInputError, InvalidNetworkTypeError

EPS = np.finfo(float).eps
EXAMPLE = Path(__file__).resolve().parents[3] / "examples" / "accuracy_vs_time.py"


@pytest.fixture(scope="module")
def report():
    return run_accuracy(quick=True)


def _rows(report, part, table=None, method=None):
    return [r for r in report.part(part)
            if (table is None or r.table == table) and (method is None or r.method == method)]


def test_report_structure(report):
    assert sorted({r.part for r in report.rows}) == [1, 2, 3, 4, 5]
    cfg = accuracy.QUICK
    for r in report.rows:
        assert (r.time is None) == (r.repeats == 0)
        assert r.time is None or r.time >= 0
    heights = cfg[1]["heights"]
    for tab, n_modes in (("lnDy", 5), ("identity", 3)):
        assert len(_rows(report, 1, tab)) == n_modes * len(heights)
    d = json.loads(report.to_json())
    assert len(d["rows"]) == len(report.rows)
    assert "Part 3" in accuracy.format_tables(report.rows)


def test_precision_exact_is_reference_and_float_is_exact_on_small_piles(report):
    cfg = accuracy.QUICK[1]
    for r in _rows(report, 1, "lnDy"):
        if r.size > cfg["exact_max_H"]:
            # no reference: nothing is claimed, exact is not run, its cost is extrapolated
            assert r.error is None or math.isinf(r.error)
            if r.method == "exact":
                assert r.time is None and r.extra["extrapolated_time"] > 0
            continue
        if r.method == "exact":
            assert r.error == 0.0
            continue
        # On the perfect lattice the scaled displacements are dyadic rationals;
        # at H <= 16 they need far fewer than 53 bits, so float64 is exact and
        # the field must equal the exact one bit for bit.  ln D_y is then formed
        # by summing N = H W squares and a log: relative rounding <= N eps.
        assert r.error <= r.extra["sites"] * EPS
        if "field" in r.extra:
            assert r.extra["field"] == 0.0
    for r in _rows(report, 1, "identity"):
        if r.method == "exact" and r.error is not None:
            assert r.error == 0.0 and r.extra["holds"] is True
        elif r.method != "exact":
            # float sums of terms cancelling by `cancellation`: error <= a few eps * it
            assert r.error <= 4 * r.extra["bound"]


def test_lndy_error_reports_overflow():
    assert _lndy_error(math.inf, 800.0) == math.inf
    assert _lndy_error(5.0, 5.0) == 0.0
    assert _lndy_error(5.0, 4.5) == pytest.approx(0.5)


def test_samples_blocks_and_reproducibility(report):
    cfg = accuracy.QUICK[2][0]
    rows = report.part(2)
    assert [int(r.param) for r in rows] == cfg["n_samples"]
    s = {r.extra["std_log_Dy"] for r in rows}
    assert len(s) == 1  # one pool per H
    for r in rows:
        n = int(r.param)
        assert r.extra["n_blocks"] == cfg["pool"] // n
        assert r.extra["se_formula"] * math.sqrt(n) == pytest.approx(r.extra["std_log_Dy"])
        assert r.extra["n_zero"] + r.extra["n_nonfinite"] <= cfg["pool"]
        assert r.error is None or (math.isfinite(r.error) and r.error > 0)
    # a sample depends on its seed only
    H = cfg["heights"][0]
    a = _one_sample(H, np.random.SeedSequence([cfg["seed"], H, 0]))
    b = _one_sample(H, np.random.SeedSequence([cfg["seed"], H, 0]))
    assert a[:2] == b[:2]


def test_samples_se_matches_formula_for_independent_samples():
    rows = samples_per_point([8], [1, 8], pool=256, seed=7)
    for r in rows:
        # the block-mean spread estimates the same s / sqrt(n) (chi^2 with >= 31
        # degrees of freedom: within a factor 1.6 with overwhelming probability)
        assert 1 / 1.6 < r.error / r.extra["se_formula"] < 1.6


def test_overconstrained_solvers(report):
    for H in accuracy.QUICK[3]["heights"]:
        rs = {(r.method, r.param): r for r in report.part(3) if r.size == H}
        full = rs[("full", None)]
        assert full.error == 0.0 and full.extra["relative_residual"] <= 1e-8
        # local and full solve the same problem directly; the local solver
        # itself refuses residuals above its CHECK_RTOL = 1e-8
        assert rs[("local first", None)].error <= 1e-8
        assert rs[("local cached", None)].error == rs[("local first", None)].error
        tols = sorted(accuracy.QUICK[3]["tolerances"])
        for name in ("cg", "minres"):
            tight, loose = rs[(name, tols[0])], rs[(name, tols[-1])]
            assert tight.extra["converged"]
            assert tight.error <= max(loose.error, 1e-10)
            assert min(tight.extra["iterations"]) >= 1


def test_iterative_time_limit_keeps_last_iterate():
    rows = overconstrained_solvers([8], tolerances=[1e-12], n_bonds=1, repeats=1,
                                   time_limit=1e-9)
    it = [r for r in rows if r.method in ("cg", "minres")]
    assert len(it) == 2
    for r in it:
        # stopped after its first iteration: flagged, measured, not hidden
        assert r.extra["converged"] is False and "time limit" in r.note
        assert r.extra["iterations"] == [1] and math.isfinite(r.error) and r.error > 0


def test_rank_methods(report):
    for r in _rows(report, 4, "generic"):
        if r.method in ("pebble", "svd default", "svd gap"):
            # jittered (generic) positions: the numerical rank is the generic one
            assert r.extra["disagreements"] == 0 and r.error == 0.0
    for r in _rows(report, 4, "perfect"):
        if r.method.startswith("svd"):
            # the generic rank is the largest rank over all placements
            assert all(x <= 0 for x in r.extra["differences"])


def test_numerical_ranks_default_is_numpy_rule():
    rng = np.random.default_rng(0)
    for m, n, k in ((12, 9, 4), (9, 12, 9), (20, 20, 13)):
        M = rng.standard_normal((m, k)) @ rng.standard_normal((k, n))
        ranks, s = numerical_ranks(M)
        assert ranks["default"] == np.linalg.matrix_rank(M) == k
        assert ranks["gap"] == k and s.size == min(m, n)


def test_sparse_qr_rank():
    pytest.importorskip("sparseqr")
    rng = np.random.default_rng(1)
    M = rng.standard_normal((30, 5)) @ rng.standard_normal((5, 20))
    assert sparse_qr_rank(M) == np.linalg.matrix_rank(M) == 5


def test_validation():
    with pytest.raises(InvalidInputError, match="heights"):
        precision_modes([0])
    with pytest.raises(InvalidNetworkTypeError, match="heights"):
        precision_modes(["8"])
    with pytest.raises(InvalidInputError, match="heights must not be empty"):
        samples_per_point([], [1])
    with pytest.raises(InvalidInputError, match="jitter"):
        rank_methods([4], jitter=0.0)
    with pytest.raises(InvalidInputError, match="time_limit"):
        overconstrained_solvers([8], time_limit=0)
    with pytest.raises(InvalidInputError, match="parts"):
        run_accuracy([6], quick=True)
    with pytest.raises(InvalidInputError, match="max_H"):
        run_accuracy([1], quick=True, max_H=0)


def test_cli_writes_json(tmp_path, capsys):
    assert cli_main(["accuracy", "--quick", "--parts", "2", "--max-H", "16", "--no-plot",
                     "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Part 2" in out and "Part 1" not in out
    d = json.loads((tmp_path / "accuracy_vs_time.json").read_text())
    assert {r["part"] for r in d["rows"]} == {2}
    assert not (tmp_path / "accuracy_vs_time.png").exists()


def test_plot(report, tmp_path):
    pytest.importorskip("matplotlib")
    path = accuracy.plot_pareto(report, tmp_path / "a.png")
    assert Path(path).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # a report of one part leaves the other panels empty (and warns about nothing)
    one = accuracy.AccuracyReport(tuple(report.part(2)), {}, {})
    assert Path(accuracy.plot_pareto(one, tmp_path / "b.png")).stat().st_size > 0


def test_example_script(tmp_path):
    proc = subprocess.run([sys.executable, str(EXAMPLE), "--quick", "--parts", "4",
                           "--no-plot", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / "accuracy_vs_time.json").exists()
