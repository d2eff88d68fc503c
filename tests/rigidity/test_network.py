""":class:`rigidity.Network`: accessors, periodic minimum image, networkx."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from hypothesis import assume, given, settings

from rigidity import Network, decompose
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError
from rigidity.testing.strategies import budget, networks


def square_with_diagonal(pinned=None):
    return Network(
        [[0, 0], [1, 0], [1, 1], [0, 1]], [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2]], pinned=pinned
    )


def test_accessors_read_only():
    net = square_with_diagonal(pinned=[3, 0])
    assert (net.n_sites, net.n_bonds) == (4, 5)
    assert net.pinned.tolist() == [0, 3]
    assert net.is_pinned.tolist() == [True, False, False, True]
    assert net.positions.dtype == np.float64 and net.bonds.dtype == np.int64
    for arr in (net.positions, net.bonds, net.pinned):
        with pytest.raises(ValueError, match="read-only"):
            arr[...] = 0
    assert net.box is None
    assert net.labels == [0, 1, 2, 3]
    assert repr(net) == "Network(n_sites=4, n_bonds=5, n_pinned=2, box=None)"


def test_inputs_are_copied():
    """The caller's arrays stay the caller's: not frozen, not shared."""
    pos = np.array([[0.0, 0.0], [1.0, 0.0]])
    bonds = np.array([[0, 1]])
    net = Network(pos, bonds)
    pos[0] = 5.0
    bonds[0] = [1, 1]
    assert net.positions[0].tolist() == [0.0, 0.0] and net.bonds.tolist() == [[0, 1]]


def test_bond_vectors_and_lengths_open():
    net = square_with_diagonal()
    assert net.bond_vectors().tolist() == [[1, 0], [0, 1], [-1, 0], [0, -1], [1, 1]]
    np.testing.assert_allclose(net.bond_lengths(), [1, 1, 1, 1, np.sqrt(2)])
    assert not net.wraps().any()


def test_periodic_minimum_image():
    pos = [[0.1, 0.2], [3.9, 0.2], [0.1, 2.8], [2.0, 1.0]]
    net = Network(pos, [[0, 1], [0, 2], [0, 3], [1, 2]], box=(4.0, 3.0))
    np.testing.assert_allclose(
        net.bond_vectors(), [[-0.2, 0.0], [0.0, -0.4], [1.9, 0.8], [0.2, -0.4]], atol=1e-12
    )
    assert net.wraps().tolist() == [True, True, False, True]
    np.testing.assert_allclose(net.bond_lengths(), np.hypot(*net.bond_vectors().T))
    np.testing.assert_allclose(net.box, [4.0, 3.0])


def test_periodic_along_one_axis_only():
    pos = [[0.1, 0.1], [3.9, 2.9]]
    net = Network(pos, [[0, 1]], box=(4.0, None))
    np.testing.assert_allclose(net.bond_vectors(), [[-0.2, 2.8]], atol=1e-12)
    assert np.isnan(net.box[1])
    assert repr(net).endswith("box=[4.0, None])")
    net = Network(pos, [[0, 1]], box=3.5)  # one length: both axes
    np.testing.assert_allclose(net.box, [3.5, 3.5])
    np.testing.assert_allclose(net.bond_vectors(), [[0.3, -0.7]], atol=1e-12)


def test_box_copy_is_independent():
    net = Network([[0, 0], [1, 0]], [[0, 1]], box=5)
    b = net.box
    b[0] = 1.0
    assert net.box[0] == 5.0


def test_decompose_uses_only_the_graph():
    a = decompose(square_with_diagonal())
    b = decompose((4, square_with_diagonal().bonds))
    assert (a.rank, a.n_clusters, a.dof) == (b.rank, b.n_clusters, b.dof)
    # pinned sites travel with the Network
    c = decompose(square_with_diagonal(pinned=[0, 1]))
    assert (c.dof, c.n_trivial, c.n_pinned) == (0, 0, 2)


# ------------------------------------------------------------------ networkx
def test_to_networkx_with_decomposition_attributes():
    net = Network(
        [[0, 0], [1, 0], [0.5, 0.8], [2, 0], [1.5, 0.8]],
        [[0, 1], [1, 2], [2, 0], [1, 3], [3, 4], [4, 1]],
        pinned=[0],
    )
    d = decompose(net)
    G = net.to_networkx(d)
    assert sorted(G.nodes) == [0, 1, 2, 3, 4]
    assert G.nodes[0] == {"pos": (0.0, 0.0), "pinned": True}
    assert G.nodes[4]["pinned"] is False
    for b, (i, j) in enumerate(net.bonds.tolist()):
        e = G.edges[i, j]
        assert e["bond"] == b
        assert e["independent"] == bool(d.independent[b])
        assert e["cluster"] == int(d.bond_cluster[b])
        assert e["overconstrained"] == bool(d.overconstrained[b])
        assert e["region"] == int(d.bond_region[b])
    assert {G.edges[0, 1]["cluster"], G.edges[3, 4]["cluster"]} == {0, 1}


def test_to_networkx_without_decomposition():
    G = square_with_diagonal().to_networkx()
    assert set(G.edges[0, 2]) == {"bond"}


def test_to_networkx_rejects_a_foreign_decomposition():
    d = decompose((3, [(0, 1)]))
    with pytest.raises(InvalidNetworkError, match="decomposition has 1 bonds, network has 5"):
        square_with_diagonal().to_networkx(d)


def test_networkx_round_trip_with_labels():
    G = nx.Graph()
    G.add_node("a", pos=(0.0, 0.0), pinned=True)
    G.add_node("b", pos=(1.0, 0.0))
    G.add_node("c", pos=(0.5, 0.8), pinned=False)
    G.add_node(("d", 1), pos=(0.5, -0.8))
    G.add_edges_from([("a", "b"), ("b", "c"), ("c", "a"), ("a", ("d", 1)), (("d", 1), "b")])
    net = Network.from_networkx(G)
    assert net.labels == ["a", "b", "c", ("d", 1)]
    assert net.pinned.tolist() == [0]
    assert net.bonds.tolist() == [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3]]
    H = net.to_networkx(decompose(net))
    assert set(H.nodes) == set(G.nodes)
    assert {frozenset(e) for e in H.edges} == {frozenset(e) for e in G.edges}
    for v in G.nodes:
        assert H.nodes[v]["pos"] == G.nodes[v]["pos"]
        assert H.nodes[v]["pinned"] == bool(G.nodes[v].get("pinned", False))
    net2 = Network.from_networkx(H)
    assert np.array_equal(net2.positions, net.positions)
    assert np.array_equal(net2.bonds, net.bonds)
    assert np.array_equal(net2.pinned, net.pinned)


@settings(max_examples=budget(40))
@given(networks(max_sites=10, pinned="maybe", lattices=False))
def test_networkx_round_trip_property(g):
    n, bonds, pinned = g
    assume(n >= 1)  # the empty graph: test_from_networkx_empty_graph
    rng = np.random.default_rng(n)
    pos = rng.random((n, 2))
    net = Network(pos, bonds, pinned=pinned)
    back = Network.from_networkx(net.to_networkx())
    assert np.array_equal(back.positions, net.positions)
    assert np.array_equal(back.pinned, net.pinned)
    assert {frozenset(b) for b in back.bonds.tolist()} == {frozenset(b) for b in bonds.tolist()}
    d1, d2 = decompose(net), decompose(back)
    assert (d1.rank, d1.dof, d1.n_clusters, d1.n_regions) == (
        d2.rank, d2.dof, d2.n_clusters, d2.n_regions
    )


def test_from_networkx_pos_dict_and_custom_attributes():
    G = nx.path_graph(3)
    pos = {0: (0, 0), 1: (1, 0), 2: (2, 1)}
    nx.set_node_attributes(G, {0: True, 2: True}, "fixed")
    net = Network.from_networkx(G, pos=pos, pinned="fixed", box=(10, None))
    assert net.pinned.tolist() == [0, 2]
    assert net.positions.tolist() == [[0, 0], [1, 0], [2, 1]]
    assert net.box[0] == 10


def test_from_networkx_missing_position():
    G = nx.path_graph(2)
    G.nodes[0]["pos"] = (0, 0)
    with pytest.raises(InvalidNetworkError, match=r"node 1 has no 'pos' attribute"):
        Network.from_networkx(G)
    with pytest.raises(InvalidNetworkError, match="node 1 has no position in pos"):
        Network.from_networkx(G, pos={0: (0, 0)})


def test_from_networkx_rejects_directed_and_parallel_edges():
    D = nx.DiGraph([(0, 1)])
    nx.set_node_attributes(D, {0: (0, 0), 1: (1, 0)}, "pos")
    with pytest.raises(InvalidNetworkTypeError, match="undirected"):
        Network.from_networkx(D)
    M = nx.MultiGraph([(0, 1), (0, 1)])
    nx.set_node_attributes(M, {0: (0, 0), 1: (1, 0)}, "pos")
    with pytest.raises(InvalidNetworkError, match="duplicate bond"):
        Network.from_networkx(M)
    M1 = nx.MultiGraph([(0, 1)])
    nx.set_node_attributes(M1, {0: (0, 0), 1: (1, 0)}, "pos")
    assert Network.from_networkx(M1).n_bonds == 1


def test_from_networkx_self_loop():
    G = nx.Graph([(0, 0)])
    G.nodes[0]["pos"] = (0, 0)
    with pytest.raises(InvalidNetworkError, match="self-loop"):
        Network.from_networkx(G)


def test_from_networkx_empty_graph():
    net = Network.from_networkx(nx.Graph())
    assert (net.n_sites, net.n_bonds) == (0, 0)
