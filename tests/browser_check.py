"""Is there a browser for the browser tests? Debian's Chromium, driven by Playwright.

``REQUIRE_BROWSER=1`` (set by CI) turns a missing browser from a loud skip into a failure.
``ROVERTWIN_CHROMIUM`` names another Chromium binary.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

DEFAULT_CHROMIUM = "/usr/bin/chromium"

CHROMIUM_ARGS = (
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
)
"""WebGL without a GPU: software rendering (SwiftShader), as on a CI machine."""


def chromium_path() -> str | None:
    """The Chromium binary to drive, or None."""
    named = os.environ.get("ROVERTWIN_CHROMIUM", DEFAULT_CHROMIUM)
    if Path(named).is_file() and os.access(named, os.X_OK):
        return named
    return shutil.which("chromium")


def browser_missing() -> str | None:
    """Why the browser tests cannot run here, or None when they can."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the Python package playwright is not installed"
    if chromium_path() is None:
        return f"no Chromium at {DEFAULT_CHROMIUM} (Debian: apt-get install chromium)"
    return None


def browser_required() -> bool:
    return os.environ.get("REQUIRE_BROWSER", "") not in ("", "0")
