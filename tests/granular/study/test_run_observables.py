"""The scene effects and observables added to the runner: the point overload
(exact top-down forces vs an independent elastic solve), the critical
stiffness scale lambda* of polydisperse overconstrained piles, the pantograph
motif density."""

import numpy as np
import pytest

from granular import TriangularPile
from granular.model.point_loads import overload_forces
from granular.study.planner import plan
from granular.study.run import _mismatch, compute_sample, run_scene, sample_pile
from granular.study.scenes import parse_scene
from rigidity import rigidity_matrix, solve_elastic
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_overload_isostatic_exact_equals_elastic(seed):
    pile = TriangularPile(12, 10, seed=seed)
    site = 9 * 10 + 4                              # layer 9, column 4
    df, floor = overload_forces(pile, site, 2.5)
    F = np.zeros((pile.n_sites, 2))
    F[site, 1] = -2.5
    el = solve_elastic(pile.network(), 1.0, loads=F)   # sparse LU, independent of the kernel
    np.testing.assert_allclose(df, el.forces, rtol=0, atol=1e-11 * np.abs(df).max())
    assert floor.sum() == pytest.approx(2.5, rel=1e-14)
    upper = pile.bonds()[:, 0]
    assert not df[upper >= 10 * 10].any()          # nothing above the loaded layer
    assert df[upper == site].sum() > 0
    # equilibrium R^T f = F at every free site
    R, _ = rigidity_matrix(pile.network())
    resid = (R.T @ df).reshape(-1, 2)[: 12 * 10] + F[: 12 * 10]
    assert np.abs(resid).max() < 1e-12 * np.abs(df).max()


def test_overload_overconstrained_and_validation():
    pile = TriangularPile(8, 8, overconstraint=0.3, seed=4)
    df, floor = overload_forces(pile, 7 * 8 + 2)
    assert floor.sum() == pytest.approx(1.0, rel=1e-10)
    with pytest.raises(InvalidNetworkError, match="site"):
        overload_forces(pile, 8 * 8)               # a floor site
    with pytest.raises(InvalidNetworkError, match="force"):
        overload_forces(pile, 3, force=0.0)
    with pytest.raises(InvalidNetworkTypeError, match="TriangularPile"):
        overload_forces("pile", 3)


def test_overload_record():
    s = parse_scene('[model]\nH = 10\nwidth = 8\n[effects]\nperturbation = "point_overload"\n'
                    'overload_site = [2, 3]\n[observables]\ncompute = ["overload_response"]\n')
    rec = compute_sample(s, plan(s).points[0], 0)["overload"]
    assert rec["site"] == (10 - 1 - 2) * 8 + 3
    assert rec["floor_total"] == pytest.approx(1.0, rel=1e-14)
    assert rec["force_check"] < 1e-10 and rec["relative_residual"] < 1e-10
    assert rec["n_loaded_bonds"] > 2 and rec["floor_participation"] >= 1
    assert np.isfinite(rec["log_Dy"])


def test_critical_scale_is_where_a_contact_opens():
    s = parse_scene("[model]\nH = 8\nwidth = 8\noverconstraint = 0.25\n"
                    "[effects]\npolydispersity = 0.004\n"
                    '[observables]\ncompute = ["critical_scale"]\n[sweep]\nseed = 3\n')
    pp = plan(s).points[0]
    rec = compute_sample(s, pp, 0)["critical"]
    lam, b = rec["critical_scale"], rec["critical_bond"]
    assert np.isfinite(lam) and lam > 0 and b >= 0
    # independent check: elastic solves at stiffness lambda k with the mismatches
    pile, ss, _ = sample_pile(s, pp, 0)
    eps = _mismatch(s, pile, ss)
    f = [solve_elastic(pile.network(), x * s.stiffness, mismatch=eps, loads=pile.loads()).forces
         for x in (0.5 * lam, lam, 1.5 * lam)]
    scale = np.abs(f[0]).max()
    assert abs(f[1][b]) < 1e-7 * scale                  # the critical bond is at zero force
    assert f[0][b] > 0 > f[2][b]                        # compressive below, tensile above
    # self stresses are linear in the mismatches: twice the polydispersity halves lambda*
    s2 = parse_scene(s.text.replace("0.004", "0.008"))
    lam2 = compute_sample(s2, plan(s2).points[0], 0)["critical"]["critical_scale"]
    assert lam2 == pytest.approx(lam / 2, rel=1e-8)


def test_critical_scale_and_pantograph_sweep(tmp_path):
    s = parse_scene("[model]\nH = 8\nwidth = 8\n[effects]\npolydispersity = 0.002\n"
                    '[observables]\ncompute = ["critical_scale"]\n'
                    "[sweep]\noverconstraint = [0.1, 0.4]\nsamples = 3\nseed = 2\n")
    res = run_scene(s, tmp_path / "c", quiet=True, figures=True)
    rows = res.rows
    import json
    for r in rows:
        lam = [json.loads((tmp_path / "c" / "samples" / f"p{r['point']:03d}_s{k:05d}.json")
                          .read_text())["critical"]["critical_scale"] for k in range(3)]
        assert r["median_critical_scale"] == np.median(lam)
        with np.load(tmp_path / "c" / "results.npz") as npz:
            assert npz[f"p{r['point']}_critical_scale"].tolist() == lam
        if res.figures:                                    # matplotlib installed
            fig = json.loads((tmp_path / "c" / "figures" / "critical_scale.json").read_text())
            assert fig[f"point {r['point']}"]["critical_scale"] == lam
        assert r["n_infinite_critical_scale"] == int(np.sum(np.isinf(lam)))
        assert r["mean_isostaticity"] > 0
    p = parse_scene('[observables]\ncompute = ["pantograph_density"]\n'
                    "[sweep]\nH = [12]\nsamples = 4\nseed = 1\n")
    row = run_scene(p, tmp_path / "p", quiet=True, figures=False).rows[0]
    from granular.observables.pantograph import amplifying_motifs
    dens = [amplifying_motifs(sample_pile(p, plan(p).points[0], k)[0]).density for k in range(4)]
    assert row["mean_pantograph_density"] == pytest.approx(np.mean(dens))


def test_O_v_of_I_sweep_results_and_figure(tmp_path):
    """O_v(I) through the runner: per-I means in the CSV row equal the sample
    records, the NPZ holds every sample, the figure's JSON the same numbers."""
    import csv
    import json
    s = parse_scene("[model]\nH = 6\n[effects]\npolydispersity = 0.2\n"
                    '[observables]\ncompute = ["O_v_of_I"]\n'
                    "[sweep]\nI = [0.01, 10.0, inf]\nsamples = 2\nseed = 8\n")
    res = run_scene(s, tmp_path, quiet=True, figures=True)
    recs = [json.loads((tmp_path / "samples" / f"p000_s{k:05d}.json").read_text())["stiff"]
            for k in range(2)]
    row = res.rows[0]
    for j, key in enumerate(("0.01", "10", "inf")):
        assert row[f"O_v(I={key})"] == pytest.approx(np.mean([r["O_v"][j] for r in recs]))
    assert row["O_v(I=0.01)"] >= row["O_v(I=10)"] >= row["O_v(I=inf)"]
    assert row["O_v(I=0.01)"] > 0.5 and row["dR"] == 0.2    # soft: almost all contacts
    assert row["max_stiff_residual"] < 1e-9
    with (tmp_path / "results.csv").open() as f:
        assert float(next(csv.DictReader(f))["O_v(I=10)"]) == row["O_v(I=10)"]
    with np.load(tmp_path / "results.npz") as npz:
        assert npz["p0_O_v_of_I_O_v"].tolist() == [r["O_v"] for r in recs]
    if res.figures:                                    # matplotlib installed
        fig = json.loads((tmp_path / "figures" / "O_v_vs_I.json").read_text())
        assert fig["point 0"]["mean_O_v"] == pytest.approx(
            [row["O_v(I=0.01)"], row["O_v(I=10)"], row["O_v(I=inf)"]])
        assert fig["point 0"]["I"] == [0.01, 10.0, float("inf")]
