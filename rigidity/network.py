"""2D bar-joint / contact networks: positions, bonds, pinned sites, periodic box."""

from __future__ import annotations

import numpy as np

from ._validation import (
    check_bond_lengths,
    validate_bonds,
    validate_box,
    validate_pinned,
    validate_positions,
)
from .exceptions import InvalidNetworkError, InvalidNetworkTypeError

__all__ = ["Network"]


class Network:
    """A 2D network of sites joined by central-force bonds.

    Parameters
    ----------
    positions : array_like of float, shape (n, 2)
        Site coordinates; finite.
    bonds : array_like of int, shape (m, 2)
        Pairs of site indices.  Self-loops, out-of-range indices and bonds of
        zero length are errors.
    pinned : array_like of int or bool mask, optional
        Sites fixed to a rigid ground (e.g. the floor of a pile).
    box : float, or sequence of two (float or None), optional
        Periodic box lengths per axis (None: that axis is open).  Bond vectors
        then use the minimum-image convention along periodic axes.
    duplicates : {"raise", "merge"}, default "raise"
        What to do with a bond listed twice: raise, or (explicitly) keep the
        first occurrence only.

    Notes
    -----
    The pebble game uses only the graph.  A bond that wraps around a
    periodic side is an ordinary edge of a finite framework: the counts are
    those of the graph, not the fixed-torus periodic counts (a later step).

    Examples
    --------
    >>> import numpy as np
    >>> from rigidity import Network
    >>> net = Network([[0, 0], [1, 0], [0.5, 0.8]], [[0, 1], [1, 2], [2, 0]])
    >>> net
    Network(n_sites=3, n_bonds=3, n_pinned=0, box=None)
    >>> np.round(net.bond_lengths(), 3).tolist()
    [1.0, 0.943, 0.943]
    """

    def __init__(self, positions, bonds, pinned=None, box=None, *, duplicates="raise"):
        pos = validate_positions(positions).copy()
        n = pos.shape[0]
        ends = validate_bonds(bonds, n, duplicates=duplicates).copy()
        pin = validate_pinned(pinned, n).copy()
        self._box = validate_box(box)
        self._positions = pos
        self._bonds = ends
        self._pinned = pin
        vec = self._raw_vectors()
        check_bond_lengths(vec, ends)
        for a in (self._positions, self._bonds, self._pinned):
            a.setflags(write=False)
        self._labels = None

    def _raw_vectors(self):
        d = self._positions[self._bonds[:, 1]] - self._positions[self._bonds[:, 0]]
        if self._box is not None:
            for ax in range(2):
                L = self._box[ax]
                if not np.isnan(L):
                    d[:, ax] -= L * np.round(d[:, ax] / L)
        return d

    # ---------------------------------------------------------------- accessors
    @property
    def positions(self) -> np.ndarray:
        """Site coordinates, shape (n_sites, 2) (read-only)."""
        return self._positions

    @property
    def bonds(self) -> np.ndarray:
        """Bond end sites, shape (n_bonds, 2) (read-only)."""
        return self._bonds

    @property
    def pinned(self) -> np.ndarray:
        """Sorted indices of pinned sites (read-only)."""
        return self._pinned

    @property
    def box(self):
        """Periodic box lengths (NaN for an open axis), or None."""
        return None if self._box is None else self._box.copy()

    @property
    def n_sites(self) -> int:
        """Number of sites."""
        return int(self._positions.shape[0])

    @property
    def n_bonds(self) -> int:
        """Number of bonds."""
        return int(self._bonds.shape[0])

    @property
    def is_pinned(self) -> np.ndarray:
        """Boolean mask of pinned sites."""
        mask = np.zeros(self.n_sites, dtype=bool)
        mask[self._pinned] = True
        return mask

    def bond_vectors(self) -> np.ndarray:
        """Vector from the first to the second site of each bond (minimum image)."""
        return self._raw_vectors()

    def bond_lengths(self) -> np.ndarray:
        """Length of each bond (minimum image)."""
        return np.hypot(*self._raw_vectors().T)

    def wraps(self) -> np.ndarray:
        """Whether each bond crosses a periodic side (its minimum image differs
        from the plain difference of positions)."""
        plain = self._positions[self._bonds[:, 1]] - self._positions[self._bonds[:, 0]]
        return np.any(plain != self._raw_vectors(), axis=1)

    # ---------------------------------------------------------------- networkx
    @classmethod
    def from_networkx(cls, G, pos="pos", pinned="pinned", box=None):
        """Build a Network from a networkx graph.

        Parameters
        ----------
        G : networkx.Graph
            Nodes may have any labels; they are numbered in ``G.nodes`` order
            (kept in :attr:`labels`).  Multigraphs with parallel edges and
            directed graphs are rejected.
        pos : str or dict, default "pos"
            Node attribute holding (x, y), or a dict node -> (x, y).
        pinned : str, default "pinned"
            Node attribute; nodes where it is true are pinned.
        box : optional
            Periodic box, as for :class:`Network`.

        Examples
        --------
        >>> import networkx as nx
        >>> G = nx.Graph()
        >>> G.add_node("a", pos=(0, 0), pinned=True)
        >>> G.add_node("b", pos=(1, 0))
        >>> G.add_edge("a", "b")
        >>> Network.from_networkx(G).pinned.tolist()
        [0]
        """
        import networkx as nx

        if G.is_directed():
            raise InvalidNetworkTypeError("from_networkx needs an undirected graph")
        nodes = list(G.nodes)
        index = {v: i for i, v in enumerate(nodes)}
        if isinstance(pos, str):
            missing = [v for v in nodes if pos not in G.nodes[v]]
            if missing:
                raise InvalidNetworkError(f"node {missing[0]!r} has no {pos!r} attribute")
            xy = [G.nodes[v][pos] for v in nodes]
        else:
            missing = [v for v in nodes if v not in pos]
            if missing:
                raise InvalidNetworkError(f"node {missing[0]!r} has no position in pos")
            xy = [pos[v] for v in nodes]
        xy = np.asarray(xy, dtype=float)
        if not nodes:
            xy = xy.reshape(0, 2)
        if G.is_multigraph():
            edges = [(index[u], index[v]) for u, v, _ in G.edges(keys=True)]
        else:
            edges = [(index[u], index[v]) for u, v in G.edges()]
        pin = [index[v] for v in nodes if G.nodes[v].get(pinned, False)]
        net = cls(xy, np.asarray(edges, dtype=np.int64).reshape(-1, 2), pinned=pin, box=box)
        net._labels = nodes
        del nx
        return net

    @property
    def labels(self):
        """Original node labels (from :meth:`from_networkx`), else ``range(n)``."""
        return list(range(self.n_sites)) if self._labels is None else list(self._labels)

    def to_networkx(self, decomposition=None):
        """Return a ``networkx.Graph`` with ``pos`` and ``pinned`` node attributes.

        Every edge carries ``bond`` (its index).  With a
        :class:`~rigidity.Decomposition` of this network, edges also carry
        ``independent``, ``cluster``, ``overconstrained`` and ``region``
        (-1 when not overconstrained).
        """
        import networkx as nx

        if decomposition is not None and decomposition.n_bonds != self.n_bonds:
            raise InvalidNetworkError(
                f"decomposition has {decomposition.n_bonds} bonds, network has {self.n_bonds}"
            )
        labels = self.labels
        G = nx.Graph()
        pinmask = self.is_pinned
        for i, v in enumerate(labels):
            G.add_node(v, pos=tuple(self._positions[i].tolist()), pinned=bool(pinmask[i]))
        for b, (i, j) in enumerate(self._bonds.tolist()):
            attrs = {"bond": b}
            if decomposition is not None:
                attrs.update(
                    independent=bool(decomposition.independent[b]),
                    cluster=int(decomposition.bond_cluster[b]),
                    overconstrained=bool(decomposition.overconstrained[b]),
                    region=int(decomposition.bond_region[b]),
                )
            G.add_edge(labels[i], labels[j], **attrs)
        return G

    def __repr__(self):
        box = None if self._box is None else [None if np.isnan(x) else float(x) for x in self._box]
        return (
            f"Network(n_sites={self.n_sites}, n_bonds={self.n_bonds}, "
            f"n_pinned={self._pinned.shape[0]}, box={box})"
        )
