"""The one error type of path loading: :class:`PathError`."""

from __future__ import annotations


class PathError(ValueError):
    """A desired path could not be read, or is not a valid path.

    Attributes:
        message: the reason, one line; also ``str(err)``.
        field: what was wrong: ``"file"`` (finding, reading or parsing the file, choosing
            the variable in a .mat) or ``"waypoints"`` (the waypoint values); may be None.
        index: 0-based index of the offending waypoint, where there is one.
    """

    def __init__(self, message: str, field: str | None = None, index: int | None = None) -> None:
        """Store the reason, flattened to a single line."""
        one_line = " ".join(message.splitlines())
        super().__init__(one_line)
        self.message = one_line
        self.field = field
        self.index = index

    def __str__(self) -> str:
        """Return the one-line message."""
        return self.message
