import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular import TriangularPile
from granular.observables.pantograph import (
    MOTIF,
    amplifying_motifs,
    exact_displacements,
    pantograph,
    pantograph_check,
)
from rigidity import decompose, solve_elastic
from rigidity.exceptions import InvalidNetworkError


def test_isostatic():
    d = decompose(pantograph().network)
    assert d.n_redundant == 0 and d.n_floppy == 0


def test_factor_exact_and_elastic():
    p = pantograph()
    assert p.factor == Fraction(2)
    c = pantograph_check(p)
    assert math.isclose(c.displacement_factor, float(p.factor), rel_tol=1e-12)
    assert math.isclose(c.displacement_x, 2 / math.sqrt(3), rel_tol=1e-12)


def test_response_identity():
    # f_B under unit weight at A equals dy_A/dl_B (independent solves)
    c = pantograph_check()
    assert math.isclose(c.force_on_b, c.displacement_factor, rel_tol=1e-12)
    assert math.isclose(abs(c.force_on_b), 2.0, rel_tol=1e-12)


def test_exact_matches_elastic_all_sites():
    p = pantograph()
    net = p.network
    eps = np.zeros(net.n_bonds)
    eps[p.bond_b] = 1.0
    u = solve_elastic(net, 1.0, mismatch=eps).displacements
    cfg = {(t + 3, c): k for (t, c), k in MOTIF.items()}
    ex = exact_displacements(cfg, ((0, -1), "LL"))
    for i, s in enumerate(p.lattice):
        w, v = ex.get(s, (0, 0))
        assert np.allclose(u[i], [float(w) * 2 / math.sqrt(3), float(v)], atol=1e-12)


def test_blocked_by_overconstraint():
    # adding the vertical bond below A (paper's example) kills the amplification
    from rigidity import Network
    p = pantograph()
    net = p.network
    idx = {s: i for i, s in enumerate(p.lattice)}
    bonds = np.vstack([net.bonds, [[p.site_a, idx[(1, 0)]]]])
    net2 = Network(net.positions, bonds, pinned=net.pinned)
    assert decompose(net2).n_redundant == 1
    eps = np.zeros(net2.n_bonds)
    eps[p.bond_b] = 1.0
    u = solve_elastic(net2, 1.0, mismatch=eps).displacements
    assert abs(u[p.site_a, 1]) < 2.0 - 0.5


def _hand_config(W=8, H=3, anchor=(4, 2), mirrored=False):
    cfg = np.zeros(H * W, dtype=int)
    code = {"S": 0, "R": 1, "L": 2}
    mir = {"S": 0, "R": 2, "L": 1}
    t0, c0 = anchor
    for (dt, dc), k in MOTIF.items():
        t, c = t0 + dt, (c0 + (-dc if mirrored else dc)) % W
        cfg[(t // 2) * W + c] = (mir if mirrored else code)[k]
    return cfg


def test_detector_hand_made():
    W = 8
    m = amplifying_motifs(config=_hand_config(W), width=W)
    assert m.anchors == (2 * W + 2,) and m.mirrored == (False,)
    assert m.per_layer.tolist() == [0, 0, 1]
    m2 = amplifying_motifs(config=_hand_config(W, mirrored=True), width=W)
    assert m2.anchors == (2 * W + 2,) and m2.mirrored == (True,)
    cfg = _hand_config(W)
    cfg[W + 1] = 2          # break one site of the motif ((3, 1) must be S? -> check a motif site)
    t, c = 4 - 2, 2         # motif site (-2, 0): L
    cfg[(t // 2) * W + c] = 0
    assert amplifying_motifs(config=cfg, width=W).anchors == ()


def test_detector_on_pile_consistent():
    pile = TriangularPile(16, seed=1)
    m = amplifying_motifs(pile)
    assert m.per_layer.sum() == len(m.anchors)
    assert m.per_layer[:1].sum() == 0


def _naive_motifs(config, W):
    """The detector written as plain loops (the original implementation)."""
    H = config.size // W
    code = {"S": 0, "R": 1, "L": 2}
    mirror = {"S": 0, "R": 2, "L": 1}
    pats = [(False, [(dt, dc, code[k]) for (dt, dc), k in MOTIF.items()]),
            (True, [(dt, -dc, mirror[k]) for (dt, dc), k in MOTIF.items()])]
    found = []
    for t in range(3, 2 * H):
        for c in range(t % 2, W, 2):
            for mir, pat in pats:
                if all(config[((t + dt) // 2) * W + (c + dc) % W] == k for dt, dc, k in pat):
                    found.append(((t // 2) * W + c, mir))
    return sorted(found)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 7), st.integers(2, 6), st.data())
def test_detector_matches_naive_loops(H, half_w, data):
    W = 2 * half_w
    # biased towards the motif's configurations so that hits occur
    cfg = np.array(data.draw(st.lists(st.sampled_from([0, 0, 1, 2]), min_size=H * W,
                                      max_size=H * W)))
    if H >= 2 and data.draw(st.booleans()):
        t0 = data.draw(st.integers(3, 2 * H - 1))
        c0 = data.draw(st.integers(0, W // 2 - 1)) * 2 + t0 % 2
        mir = data.draw(st.booleans())
        code = {"S": 0, "R": 1, "L": 2} if not mir else {"S": 0, "R": 2, "L": 1}
        for (dt, dc), k in MOTIF.items():
            cfg[((t0 + dt) // 2) * W + (c0 + (-dc if mir else dc)) % W] = code[k]
    m = amplifying_motifs(config=cfg, width=W)
    ref = _naive_motifs(cfg, W)
    assert list(zip(m.anchors, m.mirrored)) == ref
    assert m.per_layer.sum() == len(ref) and m.per_layer.shape == (H,)


def test_motif_profile_by_hand():
    from granular.observables.pantograph import motif_profile
    prof = motif_profile(12, width=8, p_S=0.4, n_samples=5, seed=7)
    seeds = np.random.SeedSequence(7).spawn(5)
    per = np.array([amplifying_motifs(TriangularPile(12, 8, p_S=0.4,
                                                     seed=np.random.default_rng(s))).per_layer
                    for s in seeds]) / 8
    assert np.allclose(prof.mean, per.mean(axis=0)[::-1])
    assert np.allclose(prof.stderr, per.std(axis=0, ddof=1)[::-1] / np.sqrt(5))
    assert prof.overall == pytest.approx(per[:, 2:].mean())
    assert prof.mean[-2:].sum() == 0          # the two bottom layers hold no anchor
    one = motif_profile(6, n_samples=1, seed=0)
    assert np.isnan(one.stderr).all() and math.isnan(one.overall_stderr)
    with pytest.raises(InvalidNetworkError):
        motif_profile(6, n_samples=0)


def test_motif_density_vanishes_without_levers():
    from granular.observables.pantograph import motif_profile
    # p_S = 1: every site S, the motif needs R and L sites
    assert motif_profile(16, p_S=1.0, n_samples=2, seed=1).overall == 0.0
