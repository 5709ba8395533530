"""Exceptions of handsearch.

Every error a user can cause is a :class:`HandsearchError`; the CLI prints its
message on one line and exits with its :attr:`~HandsearchError.exit_code` (2; 3 for a
study storage that stayed unreachable, :class:`StorageUnavailable`).  Spec errors name the file and the
key path of the offending value, and state the rule that was broken.

Examples
--------
>>> e = SpecError("hand.yaml", "fingers[1].joints[0].axis", "must be a non-zero 3-vector, got [0, 0, 0]")
>>> str(e)
'hand.yaml: fingers[1].joints[0].axis: must be a non-zero 3-vector, got [0, 0, 0]'
>>> isinstance(e, ValueError)
True
"""

from __future__ import annotations

__all__ = [
    "ExpressionError",
    "HandsearchError",
    "LayoutTimeout",
    "NumericError",
    "OutputError",
    "SpecError",
    "StorageUnavailable",
    "one_line",
]


def one_line(text: str) -> str:
    """``text`` with line breaks and other control characters escaped: errors are one line.

    Examples
    --------
    >>> one_line("got {\\n: None}")
    'got {\\\\n: None}'
    """
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class HandsearchError(Exception):
    """Base class of every error handsearch raises on purpose."""

    exit_code = 2  #: the command line's exit code for it


class SpecError(HandsearchError, ValueError):
    """A hand or design-space file breaks a rule of its schema.

    Parameters
    ----------
    source : str
        File name (or ``"<memory>"`` for specs built in code).
    key : str
        Key path inside the file, e.g. ``fingers[0].joints[1].axis``; may be empty.
    rule : str
        The rule that was broken, phrased as "must ..., got ...".
    """

    def __init__(self, source: str, key: str, rule: str) -> None:
        self.source = source
        self.key = key
        self.rule = rule
        super().__init__(source, key, rule)

    def __str__(self) -> str:
        where = f"{self.source}: {self.key}: " if self.key else f"{self.source}: "
        return one_line(where + self.rule)

    def __reduce__(self):  # errors must pickle: trials run in worker processes
        return (type(self), (self.source, self.key, self.rule))


class ExpressionError(HandsearchError, ValueError):
    """A motion expression such as ``{G(y)}·{R(C1, c1c2)}`` cannot be parsed or resolved."""


class NumericError(HandsearchError, RuntimeError):
    """The numeric engine could not reach the closure manifold (Newton did not converge)."""


class OutputError(HandsearchError, OSError):
    """A result or checkpoint file cannot be written (unwritable folder, full disk ...).

    Files already written stay as they were: every write goes to a temporary name first
    and is renamed into place only when complete (:mod:`handsearch.core.files`).
    """


class LayoutTimeout(HandsearchError, TimeoutError):
    """One layout's analysis ran past its time limit (``enumerate --layout-timeout``)."""


class StorageUnavailable(HandsearchError, ConnectionError):
    """The study storage (a database server) stayed unreachable past ``--storage-retry``:
    the worker stops without a half-told trial (exit code 3: run it again once the server
    is back, and the study continues)."""

    exit_code = 3
