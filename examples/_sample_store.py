"""A resumable store of per-sample results for the examples (JSON lines).

One file per (kind, seed, L): each finished sample is appended as one JSON
line and flushed to disk at once, so a run that is stopped loses at most the
sample in progress; a rerun with the same store reads the finished samples
and computes only the missing ones.  Valid because every sample's random
order is drawn from its own stream (seed, part, L, sample): sample ``s`` is
the same whatever run computes it.  A truncated last line (a run killed while
writing) is ignored.
"""

from __future__ import annotations

import json
import os


class SampleStore:
    """Finished samples of one (kind, seed, L), keyed by sample index.

    Examples
    --------
    >>> import tempfile
    >>> d = tempfile.mkdtemp()
    >>> st = SampleStore(d, "span", 7, 16, {"n_grid": 3})
    >>> st.add(0, {"p_span": 0.7})
    >>> SampleStore(d, "span", 7, 16, {"n_grid": 3}).get(0)
    {'p_span': 0.7}
    >>> SampleStore(d, "span", 7, 16, {"n_grid": 3}).get(1) is None
    True
    """

    def __init__(self, directory, kind, seed, L, config):
        os.makedirs(directory, exist_ok=True)
        self.path = os.path.join(directory, f"{kind}_seed{seed}_L{L}.jsonl")
        self.config = dict(config)
        self.rows = {}
        self._cut = False  # the file ends inside a line: start the next on a new line
        if os.path.exists(self.path):
            with open(self.path, "rb") as fh:
                fh.seek(0, os.SEEK_END)
                if fh.tell():
                    fh.seek(-1, os.SEEK_END)
                    self._cut = fh.read(1) != b"\n"
            with open(self.path) as fh:
                for line in fh:
                    try:
                        rec = json.loads(line)
                    except json.JSONDecodeError:  # a line cut by a kill
                        continue
                    if rec.get("config") != self.config:
                        raise ValueError(
                            f"{self.path}: sample {rec.get('sample')} was made with "
                            f"{rec.get('config')}, not {self.config}; use another store")
                    self.rows[int(rec["sample"])] = rec["data"]

    def get(self, sample):
        """The stored data of ``sample``, or None."""
        return self.rows.get(int(sample))

    def add(self, sample, data):
        """Store ``data`` (JSON-serializable) for ``sample``, on disk at once."""
        rec = {"sample": int(sample), "config": self.config, "data": data}
        with open(self.path, "a") as fh:
            fh.write(("\n" if self._cut else "") + json.dumps(rec) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        self._cut = False
        self.rows[int(sample)] = data
