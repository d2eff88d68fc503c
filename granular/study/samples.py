"""Where each sample of a scene comes from: its seed sequence, its file, and
its pile with the perturbed bonds (shared by :mod:`granular.study.run`, which
computes samples, and :mod:`granular.study.figures`, which redraws sample 0).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from granular.model.pile import TriangularPile

__all__ = ["sample_seed", "sample_path", "sample_pile"]


def sample_seed(scene, point, sample):
    """The :class:`numpy.random.SeedSequence` of one sample.

    Examples
    --------
    >>> from granular.study.scenes import parse_scene
    >>> s = parse_scene('[model]\\nH = 4\\n[observables]\\ncompute = ["D"]\\n[sweep]\\nseed = 7')
    >>> sample_seed(s, 0, 3).entropy
    [7, 0, 3]
    """
    return np.random.SeedSequence([scene.seed, point, sample])


def sample_path(out, point, sample):
    """Where sample ``sample`` of point ``point`` is stored under ``out``."""
    return Path(out) / "samples" / f"p{point:03d}_s{sample:05d}.json"


def sample_pile(scene, point_plan, sample):
    """The pile of one sample, its seed sequence and its perturbed bonds
    (``bonds``: every bottom bond, or ``scene.bonds`` of them drawn from the
    sample's seed), exactly as :func:`compute_sample` builds them."""
    pp = point_plan
    ss = sample_seed(scene, pp.index, sample)
    pile_ss, bond_ss, _ = ss.spawn(3)
    pile = TriangularPile(pp.H, scene.width, pp.overconstraint, scene.p_S, scene.weight,
                          seed=np.random.default_rng(pile_ss), stiffness=scene.stiffness)
    bonds = pile.bottom_bonds()
    if scene.bonds != "all":
        pick = np.random.default_rng(bond_ss).choice(bonds.size, scene.bonds, replace=False)
        bonds = bonds[np.sort(pick)]
    return pile, ss, bonds
