"""The field's plain (3, 3) multigraph count of frictional packings, kept as
a documented comparison with the exact :func:`~rigidity.frictional.decompose_frictional`
(it is wrong for disks: see the tests)."""

from __future__ import annotations

import numpy as np

from rigidity.exceptions import InvalidNetworkTypeError

from .decomposition import FrictionalNetwork

__all__ = ["plain_33_count"]


def plain_33_count(fnet):
    """The plain (3, 3) multigraph count of the field (not exact for disks).

    One edge per contact plus a parallel second edge per sticking contact,
    on 3 pebbles per disk, in a (3, 3) pebble game (the rule of RigidLibrary's
    ``Pebbles.py``, Henkes et al. PRL 2016); pinned disks are one rigid ground
    (as in :class:`rigidity.PebbleGame`).  It ignores that normal constraints
    pass through the centres and the parity of sticking cycles, so it can be
    wrong (never too low in the cases tested): four mutually touching disks
    with sliding contacts, or even gear rings with held centres.

    Returns
    -------
    dict
        ``rank``, ``dof`` (``3 n_free - rank``) and ``n_redundant``.

    Examples
    --------
    >>> import numpy as np
    >>> from rigidity import FrictionalNetwork, plain_33_count
    >>> h = np.sqrt(3.0)
    >>> fn = FrictionalNetwork([[0, 0], [2, 0], [1, h]], [1, 1, 1],
    ...                        [[0, 1], [1, 2], [2, 0]], sliding=[True] * 3)
    >>> plain_33_count(fn)["rank"]      # the true rank is 3
    3
    """
    from rigidity.pebble.game import PebbleGame  # here: the game imports this package

    if not isinstance(fnet, FrictionalNetwork):
        raise InvalidNetworkTypeError(
            f"plain_33_count needs a FrictionalNetwork; got {type(fnet).__name__}")
    c = fnet.contacts
    ends = np.ascontiguousarray(np.concatenate([c, c[~fnet.sliding]]), dtype=np.int64)
    game = PebbleGame(fnet.n_disks, k=3, l=3, pinned=fnet.pinned)
    game._add_validated(ends)  # parallel edges are meant here; validated by the network
    n_free = fnet.n_disks - fnet.pinned.shape[0]
    return {"rank": game.rank, "dof": 3 * n_free - game.rank,
            "n_redundant": ends.shape[0] - game.rank}
