"""Mechanics of stiff granular piles (the triangular-pile model of Moukarzel 1998).

Work in progress: this package will hold the isostatic and overconstrained
triangular piles, induced displacements and the declarative scenes, built on
:mod:`rigidity`.
"""

__all__: list[str] = []
