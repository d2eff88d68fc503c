"""granular.observables.stiff_response: D_y of the active network of a stiff pile."""

import math

import numpy as np
import pytest

from granular.observables.stiff_limit import stiff_pile_problem
from granular.observables.stiff_response import stiff_pile_response, stiff_pile_responses
from rigidity import Network, rigid_limit, solve_unilateral
from rigidity.exceptions import InvalidInputError, InvalidNetworkError, InvalidNetworkTypeError
from tests.naive import dense_R


def _dense_response(H, W, I, seed, bond, dR=0.1):
    """Independent dense solve: active contacts, dense R, least-norm u with
    R_A u = dl e_b projected on the complement of the floppy motions
    (pseudo-inverse of the dense stiffness matrix, unit stiffness)."""
    dy, act = _dense_dy(H, W, I, seed, bond, dR)
    return float(np.log(dy @ dy)), act


def _dense_dy(H, W, I, seed, bond, dR=0.1):
    pile, _, eps, F = stiff_pile_problem(H, W, dR, seed)
    net = pile.network()
    st = rigid_limit(net, eps, F) if math.isinf(I) else \
        solve_unilateral(net, 1.0, eps, F, I * H / dR)
    act = np.flatnonzero(st.active)
    sub = Network(net.positions, net.bonds[act], pinned=net.pinned, box=(net.box[0], None))
    R = dense_R(sub)
    mis = np.zeros(act.size)
    mis[int(np.searchsorted(act, bond))] = 1.0
    A = R.T @ R
    # least sum_i w_i |u_i|^2 among the minimisers: u = W^-1/2 pinv(W^-1/2 A W^-1/2) W^-1/2 b
    w = np.repeat(np.bincount(sub.bonds.ravel(), minlength=sub.n_sites)[~sub.is_pinned], 2)
    s = 1 / np.sqrt(w.astype(float))
    u = s * (np.linalg.pinv(s[:, None] * A * s[None, :], rcond=1e-10) @ (s * (R.T @ mis)))
    N = H * W
    dy = u.reshape(-1, 2)[:N, 1]
    return dy, act


@pytest.mark.parametrize("I", [1e-2, 1e2, math.inf])
def test_histogram_matches_dense_field(I):
    """P_h of each response against numpy's binning of the dense solve's dy: every
    site counted once per height; counts agree except for values the two solves
    may place differently (within 1e-6 of a bin edge in ln|dy|, or |dy| between
    1e-14 and 1e-8, where 'zero within accuracy' is decided)."""
    H = W = 6
    edges = np.arange(-40.0, 10.5, 1.0)
    heights = [0, 2, 5]
    rs, = stiff_pile_responses(H, [I], width=W, seed=1, heights=heights, bins=edges)
    assert rs
    for r in rs:
        h = r.histogram
        assert np.array_equal(h.total, np.full(3, W)) and h.n_samples == 1
        dy, _ = _dense_dy(H, W, I, 1, r.bond)
        for j, k in enumerate(heights):
            y = dy[k * W:(k + 1) * W]
            a = np.abs(y)
            lg = np.log(np.where(a > 0, a, 1.0))
            near = np.min(np.abs(lg[:, None] - edges[None, :]), axis=1) < 1e-6
            amb = int(np.count_nonzero(((a > 1e-14) & (a < 1e-8)) | near))
            big = a >= 1e-8
            pos, _ = np.histogram(lg[big & (y > 0)], edges)
            neg, _ = np.histogram(lg[big & (y < 0)], edges)
            diff = (np.abs(h.positive[j] - pos).sum() + np.abs(h.negative[j] - neg).sum()
                    + abs(int(h.zeros[j]) - int(np.count_nonzero(a <= 1e-14))))
            assert diff <= 2 * amb, (I, r.bond, k)


def test_histogram_validation_before_solve():
    with pytest.raises(InvalidInputError):
        stiff_pile_responses(4, [1.0], seed=0, heights=[4])
    with pytest.raises(InvalidInputError):
        stiff_pile_responses(4, [1.0], seed=0, heights=[0], bins=[1.0, 0.0])
    with pytest.raises(InvalidNetworkTypeError):
        stiff_pile_responses(4, [1.0], seed=0, heights=[0.5])


@pytest.mark.parametrize("I", [1e-2, 1.0, math.inf])
@pytest.mark.parametrize("seed", [0, 3])
def test_matches_dense_least_norm_solve(I, seed):
    rs, = stiff_pile_responses(4, [I], width=4, seed=seed)
    assert rs, "no active bottom contact"
    for r in rs:
        ln_dense, act = _dense_response(4, 4, I, seed, r.bond)
        assert r.bond in act and r.bond < 12
        assert r.ln_Dy == pytest.approx(ln_dense, abs=1e-7)
        assert r.elastic_residual < 1e-8 and r.contact_residual < 1e-9
        assert r.n_active == act.size and r.floppy_gauge == "least-norm"
        assert r.n_active - 2 * r.n_sites == r.n_redundant - r.n_floppy
        assert r.isostatic == (r.n_redundant == 0 and r.n_floppy == 0)
        if r.n_floppy == 0:
            assert r.n_unheld == 0 and r.ln_Dy_rigid == pytest.approx(r.ln_Dy, abs=1e-12)
        assert r.ln_Dy_rigid <= r.ln_Dy + 1e-12


def test_rigid_limit_has_no_redundant_contact_and_soft_is_rigid():
    (hi,), (lo,) = stiff_pile_responses(6, [math.inf], seed=2, bonds="random"), \
        stiff_pile_responses(6, [1e-3], seed=2, bonds="random")
    assert hi[0].n_redundant == 0 and hi[0].scale == math.inf
    assert lo[0].n_floppy == 0 and lo[0].n_redundant > 0 and not lo[0].isostatic


def test_response_is_linear_in_dl_and_fixed_bond():
    a = stiff_pile_response(5, I=1.0, seed=4)
    b = stiff_pile_response(5, I=1.0, seed=4, bond=a.bond, dl=2.0)
    assert b.bond == a.bond
    assert b.ln_Dy == pytest.approx(a.ln_Dy + 2 * math.log(2.0), abs=1e-9)


def test_random_choice_is_reproducible_and_among_all():
    every, = stiff_pile_responses(5, [math.inf], seed=7)
    r1 = stiff_pile_response(5, seed=7)
    r2 = stiff_pile_response(5, seed=7)
    assert r1 == r2 and r1.bond in [r.bond for r in every]


@pytest.mark.parametrize("kwargs", [
    dict(H=0, I_values=[1.0]),
    dict(H=4, I_values=[]),
    dict(H=4, I_values=[-1.0]),
    dict(H=4, I_values=[float("nan")]),
    dict(H=4, I_values=[1.0], polydispersity=1.5),
    dict(H=4, I_values=[1.0], dl=0.0),
    dict(H=4, I_values=[1.0], dl=float("inf")),
    dict(H=4, I_values=[1.0], bonds="some"),
    dict(H=4, I_values=[1.0], bonds=True),
    dict(H=4, I_values=[1.0], bonds=12),
    dict(H=4, I_values=[1.0], bonds=-1),
])
def test_bad_input_raises(kwargs):
    with pytest.raises(InvalidNetworkError):
        stiff_pile_responses(**kwargs)


def test_inactive_bond_raises():
    every, = stiff_pile_responses(4, [math.inf], width=4, seed=0)
    active = {r.bond for r in every}
    inactive = [b for b in range(12) if b not in active]
    assert inactive, "all bottom contacts active: pick another seed"
    with pytest.raises(InvalidNetworkError, match="not active"):
        stiff_pile_responses(4, [math.inf], width=4, seed=0, bonds=inactive[0])
