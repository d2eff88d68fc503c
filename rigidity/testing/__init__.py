"""Testing helpers for :mod:`rigidity`.

:mod:`rigidity.testing.strategies` holds `hypothesis`_ strategies that draw
small networks (random graphs, Laman graphs built by Henneberg moves, diluted
triangular lattices, optionally with pinned sites).  It needs ``hypothesis``
(the ``test`` extra) and is not imported by ``import rigidity.testing``.

.. _hypothesis: https://hypothesis.readthedocs.io
"""
