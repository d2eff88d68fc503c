"""Bad input is rejected before any kernel runs, with a message naming it;
nothing is silently repaired."""

from __future__ import annotations

import numpy as np
import pytest

from rigidity import Network, PebbleGame, decompose
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError, RigidityError

POS3 = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]]
TRI = [[0, 1], [1, 2], [2, 0]]


def test_exception_hierarchy():
    assert issubclass(InvalidNetworkError, ValueError)
    assert issubclass(InvalidNetworkError, RigidityError)
    assert issubclass(InvalidNetworkTypeError, TypeError)
    assert issubclass(InvalidNetworkTypeError, RigidityError)


# ------------------------------------------------------------------ positions
def test_positions_wrong_shape():
    with pytest.raises(InvalidNetworkError, match=r"positions must have shape \(n, 2\)"):
        Network(np.zeros((3, 3)), [])


def test_positions_one_dimensional():
    with pytest.raises(InvalidNetworkError, match=r"positions must have shape"):
        Network([0.0, 1.0, 2.0], [])


def test_positions_wrong_dtype():
    with pytest.raises(InvalidNetworkTypeError, match="real numeric array"):
        Network([["a", "b"], ["c", "d"]], [])


def test_positions_complex_dtype():
    with pytest.raises(InvalidNetworkTypeError, match="real numeric array"):
        Network(np.zeros((2, 2), dtype=complex), [])


def test_positions_nan():
    with pytest.raises(InvalidNetworkError, match=r"finite; site 1 has"):
        Network([[0, 0], [np.nan, 1]], [])


def test_positions_inf():
    with pytest.raises(InvalidNetworkError, match=r"finite; site 0 has"):
        Network([[np.inf, 0], [1, 1]], [])


def test_empty_positions_accepted():
    net = Network(np.zeros((0, 2)), np.zeros((0, 2), dtype=int))
    assert (net.n_sites, net.n_bonds) == (0, 0)
    assert Network([], []).n_sites == 0


# ---------------------------------------------------------------------- bonds
def test_bonds_wrong_shape():
    with pytest.raises(InvalidNetworkError, match=r"bonds must have shape \(m, 2\)"):
        Network(POS3, [[0, 1, 2]])


def test_bonds_float_dtype():
    with pytest.raises(InvalidNetworkTypeError, match="integer array of site indices"):
        Network(POS3, [[0.0, 1.0]])


def test_bonds_bool_dtype():
    with pytest.raises(InvalidNetworkTypeError, match="integer array of site indices"):
        decompose((3, np.array([[True, False]])))


def test_bond_index_out_of_range():
    with pytest.raises(InvalidNetworkError,
                       match=r"bond 1 = \[1, 3\] has a site index out of range"):
        Network(POS3, [[0, 1], [1, 3]])


def test_bond_index_negative():
    with pytest.raises(InvalidNetworkError, match=r"bond 0 = \[-1, 2\] .*out of range"):
        decompose((3, [[-1, 2]]))


def test_self_loop():
    with pytest.raises(InvalidNetworkError, match=r"bond 2 = \[2, 2\] is a self-loop"):
        Network(POS3, [[0, 1], [1, 2], [2, 2]])


def test_duplicate_bond():
    with pytest.raises(InvalidNetworkError, match="duplicate bond: bonds 0 and 2"):
        Network(POS3, [[0, 1], [1, 2], [0, 1]])


def test_duplicate_bond_reversed_orientation():
    with pytest.raises(InvalidNetworkError,
                       match="duplicate bond: bonds 1 and 3 both join sites 1 and 2"):
        Network(POS3, [[0, 1], [1, 2], [2, 0], [2, 1]])


def test_duplicate_bond_in_decompose_tuple():
    with pytest.raises(InvalidNetworkError, match="duplicate bond"):
        decompose((3, [[0, 1], [1, 0]]))


def test_duplicates_merge_keeps_the_first():
    net = Network(POS3, [[1, 0], [1, 2], [0, 1], [2, 1], [2, 0]], duplicates="merge")
    assert net.bonds.tolist() == [[1, 0], [1, 2], [2, 0]]


def test_duplicates_bad_option():
    with pytest.raises(InvalidNetworkError, match="duplicates must be 'raise' or 'merge'"):
        Network(POS3, TRI, duplicates="ignore")


def test_zero_length_bond():
    with pytest.raises(InvalidNetworkError, match=r"bond 1 = \[1, 2\] has zero length"):
        Network([[0, 0], [1, 0], [1, 0]], [[0, 1], [1, 2]])


def test_zero_length_bond_via_periodic_minimum_image():
    # (0, 0) and (4, 0) coincide in a box of length 4
    with pytest.raises(InvalidNetworkError, match="zero length .*minimum-image"):
        Network([[0, 0], [4, 0]], [[0, 1]], box=4)
    # not periodic along x: a fine bond
    assert Network([[0, 0], [4, 0]], [[0, 1]], box=(None, 4)).n_bonds == 1


# --------------------------------------------------------------------- pinned
def test_pinned_out_of_range():
    with pytest.raises(InvalidNetworkError, match=r"pinned\[1\] = 3 is out of range"):
        Network(POS3, TRI, pinned=[0, 3])


def test_pinned_negative():
    with pytest.raises(InvalidNetworkError, match=r"pinned\[0\] = -1 is out of range"):
        PebbleGame(3, pinned=[-1])


def test_pinned_duplicate():
    with pytest.raises(InvalidNetworkError, match="pinned site 2 is listed more than once"):
        decompose((3, TRI), pinned=[2, 0, 2])


def test_pinned_mask_wrong_shape():
    with pytest.raises(InvalidNetworkError, match=r"boolean pinned mask must have shape \(3,\)"):
        Network(POS3, TRI, pinned=[True, False])


def test_pinned_float_dtype():
    with pytest.raises(InvalidNetworkTypeError, match="pinned must be integer site indices"):
        PebbleGame(3, pinned=[0.0, 1.0])


def test_pinned_two_dimensional():
    with pytest.raises(InvalidNetworkError, match="pinned must be one-dimensional"):
        PebbleGame(3, pinned=[[0, 1]])


# ------------------------------------------------------------------------ box
@pytest.mark.parametrize("box", [0, -1.0, np.inf, np.nan, (1.0, -2.0)])
def test_bad_box_length(box):
    with pytest.raises(InvalidNetworkError, match=r"box\[\d\] must be a positive finite length"):
        Network(POS3, TRI, box=box)


def test_box_wrong_length():
    with pytest.raises(InvalidNetworkError, match="box must be None, a length"):
        Network(POS3, TRI, box=(1.0, 2.0, 3.0))


def test_box_not_a_number():
    with pytest.raises(InvalidNetworkTypeError, match=r"box\[0\] must be a number or None"):
        Network(POS3, TRI, box=("wide", 2.0))


def test_box_all_none_is_no_box():
    assert Network(POS3, TRI, box=(None, None)).box is None


# -------------------------------------------------------------- n_sites, k, l
@pytest.mark.parametrize("n", [2.0, "3", True, None])
def test_n_sites_type(n):
    with pytest.raises(InvalidNetworkTypeError, match="n_sites must be a non-negative integer"):
        PebbleGame(n)


def test_n_sites_negative():
    with pytest.raises(InvalidNetworkError, match="n_sites must be >= 0; got -1"):
        decompose((-1, []))


@pytest.mark.parametrize(
    "k, l, match",
    [
        (0, 0, "k must be >= 1; got k=0"),
        (2, 4, r"0 <= l < 2k; got k=2, l=4"),
        (2, -1, r"0 <= l < 2k; got k=2, l=-1"),
        (1, 2, r"0 <= l < 2k; got k=1, l=2"),
    ],
)
def test_bad_kl(k, l, match):
    with pytest.raises(InvalidNetworkError, match=match):
        PebbleGame(3, k=k, l=l)
    with pytest.raises(InvalidNetworkError, match=match):
        decompose((3, TRI), k=k, l=l)


@pytest.mark.parametrize("k, l", [(2.0, 3), (2, "3"), (True, 1)])
def test_kl_type(k, l):
    with pytest.raises(InvalidNetworkTypeError, match="must be an integer"):
        PebbleGame(3, k=k, l=l)


# ----------------------------------------------------------------- PebbleGame
def test_pebble_game_duplicate_bond():
    game = PebbleGame(3)
    game.add_bond(0, 1)
    with pytest.raises(InvalidNetworkError, match=r"bond \[0, 1\] is already in the game"):
        game.add_bond(0, 1)


def test_pebble_game_duplicate_bond_reversed():
    game = PebbleGame(3)
    game.add_bonds([(0, 1), (1, 2)])
    with pytest.raises(InvalidNetworkError, match=r"bond \[2, 1\] is already in the game"):
        game.add_bond(2, 1)


def test_pebble_game_duplicate_within_batch():
    game = PebbleGame(3)
    with pytest.raises(InvalidNetworkError, match="duplicate bond"):
        game.add_bonds([(0, 1), (1, 2), (1, 0)])
    assert game.n_bonds == 0


def test_pebble_game_bad_bond():
    game = PebbleGame(3)
    with pytest.raises(InvalidNetworkError, match="out of range"):
        game.add_bond(0, 3)
    with pytest.raises(InvalidNetworkError, match="self-loop"):
        game.add_bond(1, 1)
    with pytest.raises(InvalidNetworkTypeError, match="integer array"):
        game.add_bonds([[0.5, 1.0]])


# ----------------------------------------------------------------- decompose
def test_decompose_pinned_and_network_both():
    with pytest.raises(InvalidNetworkError, match="pinned= is only for the"):
        decompose(Network(POS3, TRI), pinned=[0])


def test_decompose_wrong_type():
    with pytest.raises(InvalidNetworkTypeError, match="got ndarray"):
        decompose(np.array(TRI))


def test_empty_bond_list_of_any_dtype():
    assert decompose((3, np.zeros((0, 2)))).n_bonds == 0
    assert decompose((3, [])).n_bonds == 0
