"""The pins: every dependency pyproject.toml names is pinned, within its range, once."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

REPO = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
PIN = re.compile(r"([A-Za-z0-9][A-Za-z0-9._-]*)==([A-Za-z0-9.+!-]+)")


def pins(name: str) -> dict[str, Version]:
    """``name==version`` lines of a lock file, by canonical name (comments skipped)."""
    out: dict[str, Version] = {}
    for line in (REPO / name).read_text(encoding="utf-8").splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        match = PIN.fullmatch(line.strip())
        assert match, f"{name}: not a name==version line: {line!r}"
        key = canonicalize_name(match[1])
        assert key not in out, f"{name}: {key} pinned twice"
        out[key] = Version(match[2])
    return out


RUNTIME = pins("requirements.lock")
DEV = pins("requirements-dev.lock")


def unpinned(requirements: list[str], lock: dict[str, Version]) -> list[str]:
    """The requirements that the lock does not pin, or pins outside their range."""
    bad = []
    for text in requirements:
        req = Requirement(text)
        version = lock.get(canonicalize_name(req.name))
        if version is None or not req.specifier.contains(version, prereleases=True):
            bad.append(f"{text} (locked: {version})")
    return bad


def test_every_runtime_dependency_is_pinned_in_the_runtime_lock() -> None:
    assert unpinned(PYPROJECT["project"]["dependencies"], RUNTIME) == []


def test_every_dev_dependency_is_pinned() -> None:
    dev = PYPROJECT["project"]["optional-dependencies"]["dev"]
    assert unpinned(dev, {**RUNTIME, **DEV}) == []


def test_the_build_backend_is_pinned_for_the_image() -> None:
    assert unpinned(PYPROJECT["build-system"]["requires"], RUNTIME) == []


def test_the_two_locks_do_not_overlap() -> None:
    assert set(RUNTIME) & set(DEV) == set()


def test_the_lock_is_for_the_images_python() -> None:
    header = (REPO / "requirements.lock").read_text(encoding="utf-8")
    locked = re.search(r"Python (\d+\.\d+)\.\d+", header)
    image = re.search(r"PYTHON_IMAGE=python:(\d+\.\d+)-", (REPO / "Dockerfile").read_text())
    assert locked and image and locked[1] == image[1]


def test_make_installs_with_the_locks_as_constraints() -> None:
    makefile = (REPO / "Makefile").read_text(encoding="utf-8")
    stamp = re.search(r"^\$\(STAMP\):(.*)$", makefile, re.MULTILINE)
    assert stamp and "$(LOCK)" in stamp[1] and "$(DEV_LOCK)" in stamp[1]
    assert re.search(r"pip install .*\$\(PINS\) -e '\.\[dev\]'", makefile)
    assert "PINS     := -c $(LOCK) -c $(DEV_LOCK)" in makefile
