"""Shared helpers of the LAMMPS scripts ``lammps_piles.py`` and ``frictional_pile.py``:
finding the binary and storing settled piles.  Not a public module."""

from __future__ import annotations

import os
import shutil
from pathlib import Path


def find_lammps():
    """Path of a LAMMPS binary (``$LAMMPS``, ``lmp``, ``lmp_serial``), or None."""
    for name in (os.environ.get("LAMMPS"), "lmp", "lmp_serial", "lammps"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def store_settled(dest, template, prefixes):
    """Copy the input ``template`` and each settled pile's ``.dump``, ``.pairs.dump`` and
    ``.json`` (``prefix + ext``) into the folder ``dest`` (made if missing)."""
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy(template, dest / Path(template).name)
    for p in prefixes:
        for ext in (".dump", ".pairs.dump", ".json"):
            shutil.copy(str(p) + ext, dest / (Path(p).name + ext))
