"""Exceptions of :mod:`granular` beyond those of :mod:`rigidity.exceptions`.

Everything derives from :class:`rigidity.exceptions.RigidityError`, the one
hierarchy of the package.
"""

from __future__ import annotations

from rigidity.exceptions import RigidityError

__all__ = ["SceneError", "SweepError"]


class SceneError(RigidityError, ValueError):
    """A scene file is invalid: unknown key, wrong type, impossible combination.

    Raised before anything is computed.  ``key`` is the dotted key
    (``"model.H"``; None for the whole file) and ``line`` its 1-based line in
    the file (None when it cannot be located, e.g. a missing key); both are
    in the message.

    Examples
    --------
    >>> e = SceneError("must be an integer", key="model.H", line=3, source="a.toml")
    >>> str(e)
    'a.toml:3: model.H: must be an integer'
    >>> isinstance(e, ValueError) and isinstance(e, RigidityError)
    True
    """

    def __init__(self, message, *, key=None, line=None, source=None):
        self.key, self.line, self.source = key, line, source
        where = source or "<scene>"
        if line is not None:
            where += f":{line}"
        text = f"{where}: {key}: {message}" if key else f"{where}: {message}"
        super().__init__(text)


class SweepError(RigidityError, RuntimeError):
    """A sweep could not finish (e.g. its worker processes kept dying).

    Finished samples stay on disk; the message says how to resume.

    Examples
    --------
    >>> isinstance(SweepError("x"), RuntimeError)
    True
    """
