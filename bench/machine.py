"""The machine a benchmark ran on: CPU model, cores, memory, OS, Python and MuJoCo versions.

Read from ``/proc/cpuinfo`` and ``/proc/meminfo`` (Linux); "unknown" where a figure cannot
be read (another OS).
"""

from __future__ import annotations

import contextlib
import importlib.metadata
import os
import platform
from dataclasses import dataclass
from pathlib import Path

GIB = 2**30


@dataclass(frozen=True)
class Machine:
    """What the figures were measured on."""

    cpu_model: str
    cores: int
    memory_gib: float | None
    system: str
    python: str
    mujoco: str
    load_1min: float | None = None
    """The 1-minute load average when the run started (others' work on the machine)."""

    def describe(self) -> str:
        """One line: ``Intel Xeon …, 2 cores, 23.5 GiB memory, Linux 6.1; Python 3.11.7, …``."""
        memory = f"{self.memory_gib:.1f} GiB memory" if self.memory_gib else "memory unknown"
        load = "" if self.load_1min is None else f"; load average {self.load_1min:.1f} at the start"
        return (
            f"{self.cpu_model}, {self.cores} cores, {memory}, {self.system}; "
            f"Python {self.python}, MuJoCo {self.mujoco}{load}"
        )


def cpu_model(cpuinfo: str) -> str:
    """The first CPU of ``/proc/cpuinfo``'s text: ``AMD EPYC (family 25, model 17, 2.6 GHz)``.

    A virtual machine's model name can be as short as the vendor's line, so the family,
    model and clock are added when given ("unknown CPU" without a model name).
    """
    fields: dict[str, str] = {}
    for line in cpuinfo.splitlines():
        name, sep, value = line.partition(":")
        if not sep:
            continue
        if name.strip() == "processor" and fields:
            break  # the first processor's block only
        fields.setdefault(name.strip(), " ".join(value.split()))
    model = fields.get("model name")
    if not model:
        return "unknown CPU"
    extra = []
    if fields.get("cpu family") and fields.get("model"):
        extra.append(f"family {fields['cpu family']}, model {fields['model']}")
    with contextlib.suppress(KeyError, ValueError):
        extra.append(f"{float(fields['cpu MHz']) / 1000:.1f} GHz")
    return f"{model} ({', '.join(extra)})" if extra else model


def memory_gib(meminfo: str) -> float | None:
    """``MemTotal`` of ``/proc/meminfo``'s text [GiB] (None if absent)."""
    for line in meminfo.splitlines():
        if line.startswith("MemTotal:"):
            kib = int(line.split()[1])
            return kib * 1024 / GIB
    return None


def _read(path: str) -> str:
    try:
        return Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def load_average() -> float | None:
    """The 1-minute load average (None where the OS has none)."""
    try:
        return os.getloadavg()[0]
    except OSError:
        return None


def this_machine(load_1min: float | None = None) -> Machine:
    """The machine this process runs on (``load_1min``: as measured when the run started)."""
    return Machine(
        cpu_model=cpu_model(_read("/proc/cpuinfo")),
        cores=os.cpu_count() or 1,
        memory_gib=memory_gib(_read("/proc/meminfo")),
        system=f"{platform.system()} {platform.release()}",
        python=platform.python_version(),
        mujoco=_version("mujoco"),
        load_1min=load_1min,
    )
