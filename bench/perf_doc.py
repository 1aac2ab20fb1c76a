"""``docs/performance.md``: the latest suite table, with when, where and how it was measured.

The suite's part of the file lies between two marker lines; the text around them is kept as
written. A file without the markers gets them appended.
"""

from __future__ import annotations

from pathlib import Path
from typing import Final

BEGIN: Final = "<!-- bench-table:begin (written by python -m bench.suite --write-docs) -->"
END: Final = "<!-- bench-table:end -->"


def section(table_md: str, *, when: str, machine: str, command: str, quick: bool) -> str:
    """The generated part: date, machine, command, then the table."""
    note = (
        " With `--quick`: each script runs briefly (one repeat, two missions per path, "
        "a 5 s load), so the figures are rougher than a full run's."
        if quick
        else ""
    )
    return "\n".join(
        [
            BEGIN,
            f"Measured {when} on {machine}.",
            "",
            f"Command: `{command}`.{note}",
            "",
            table_md,
            END,
        ]
    )


def rewrite(doc: Path, generated: str) -> None:
    """Replace the marked section of ``doc`` (or append it) with ``generated``."""
    text = doc.read_text(encoding="utf-8") if doc.exists() else "# Performance\n"
    start, stop = text.find(BEGIN), text.find(END)
    if start >= 0 and stop > start:
        text = text[:start] + generated + text[stop + len(END) :]
    else:
        text = text.rstrip("\n") + "\n\n" + generated + "\n"
    doc.parent.mkdir(parents=True, exist_ok=True)
    doc.write_text(text, encoding="utf-8")
