"""Reading and writing networks and decomposition labels.

:func:`read_network` reads ``npz``, ``csv`` and LAMMPS dump files
(:mod:`~rigidity.io.formats`; the LAMMPS reader is the private ``_lammps``);
:func:`write_network`, :func:`write_labels` and :func:`read_labels` write and
read the package's own formats; :func:`~rigidity.io.frictional.read_frictional` reads
frictional LAMMPS packings (atoms and pair forces) into a :class:`~rigidity.FrictionalNetwork`.
"""

from .formats import FORMATS, guess_format, read_labels, read_network, write_labels, write_network
from .frictional import FrictionalDump, read_frictional, write_frictional_labels

__all__ = ["read_network", "write_network", "write_labels", "read_labels", "guess_format",
           "read_frictional", "FrictionalDump", "write_frictional_labels",
           "FORMATS"]
