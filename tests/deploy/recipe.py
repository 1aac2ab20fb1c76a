"""Reading the Dockerfile and .dockerignore the way Docker does, closely enough for the tests.

``instructions`` gives each stage's instructions (continuation lines joined, comments
dropped); ``env_of`` applies a stage's ``ENV`` lines; ``json_form`` reads an exec-form
``CMD``; ``context_files`` lists what a build context would hold after ``.dockerignore``.
"""

from __future__ import annotations

import json
import os
import re
import shlex
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Instruction:
    keyword: str
    """Upper-case: ``RUN``, ``ENV`` …"""
    args: str


def instructions(text: str) -> list[list[Instruction]]:
    """The instructions of each stage (``FROM`` starts one; ``ARG`` before it is stage 0)."""
    stages: list[list[Instruction]] = [[]]
    logical = ""
    for raw in text.splitlines():
        line = raw.strip()
        if not logical and (not line or line.startswith("#")):
            continue
        if logical and line.startswith("#"):
            continue  # a comment inside a continued instruction
        if line.endswith("\\"):
            logical += line[:-1] + " "
            continue
        logical += line
        keyword, _, args = logical.strip().partition(" ")
        logical = ""
        if keyword.upper() == "FROM":
            stages.append([])
        stages[-1].append(Instruction(keyword.upper(), args.strip()))
    return stages


def one(stage: list[Instruction], keyword: str) -> str:
    """The arguments of the stage's last ``keyword`` instruction (Docker keeps the last)."""
    found = [i.args for i in stage if i.keyword == keyword]
    if not found:
        raise AssertionError(f"no {keyword} in the stage")
    return found[-1]


def expand(value: str, env: Mapping[str, str]) -> str:
    """``$NAME`` and ``${NAME}`` replaced from ``env`` (empty when unset)."""
    return re.sub(r"\$(?:\{(\w+)\}|(\w+))", lambda m: env.get(m.group(1) or m.group(2), ""), value)


def env_of(stage: list[Instruction], base: Mapping[str, str]) -> dict[str, str]:
    """``base`` with the stage's ``ENV KEY=VALUE …`` lines applied in order."""
    env = dict(base)
    for instruction in stage:
        if instruction.keyword != "ENV":
            continue
        for word in shlex.split(instruction.args):
            name, sep, value = word.partition("=")
            if not sep:
                raise AssertionError(f"ENV {instruction.args!r}: use the KEY=VALUE form")
            env[name] = expand(value, env)
    return env


def json_form(args: str) -> list[str]:
    """An exec-form argument list (``["rovertwin", "serve"]``); AssertionError otherwise."""
    value = json.loads(args)
    assert isinstance(value, list) and all(isinstance(v, str) for v in value), args
    return value


def healthcheck(args: str) -> tuple[dict[str, str], list[str]]:
    """``HEALTHCHECK --interval=30s … CMD [...]``: its options and its command."""
    options_text, sep, command = args.partition("CMD ")
    assert sep, f"HEALTHCHECK without CMD: {args!r}"
    options = dict(o.lstrip("-").split("=", 1) for o in options_text.split())
    return options, json_form(command.strip())


def _pattern(pattern: str) -> re.Pattern[str]:
    """A .dockerignore pattern as a regex over '/'-separated paths relative to the root."""
    out = ""
    i = 0
    while i < len(pattern):
        c = pattern[i]
        if pattern.startswith("**/", i):
            out += "(?:.*/)?"
            i += 3
            continue
        if pattern.startswith("**", i):
            out += ".*"
            i += 2
            continue
        out += {"*": "[^/]*", "?": "[^/]"}.get(c, re.escape(c))
        i += 1
    return re.compile(out)


def ignore_rules(text: str) -> list[tuple[bool, re.Pattern[str]]]:
    """(exclude?, pattern) of each line of a .dockerignore, in order."""
    rules = []
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        negate = line.startswith("!")
        clean = os.path.normpath(line.lstrip("!").strip()).lstrip("/")
        rules.append((not negate, _pattern(clean)))
    return rules


def ignored(rel: str, rules: list[tuple[bool, re.Pattern[str]]]) -> bool:
    """Whether ``rel`` (or a folder above it) is excluded; the last matching rule wins."""
    parts = rel.split("/")
    prefixes = ["/".join(parts[: k + 1]) for k in range(len(parts))]
    result = False
    for exclude, pattern in rules:
        if any(pattern.fullmatch(p) for p in prefixes):
            result = exclude
    return result


def context_files(root: Path, dockerignore: str) -> Iterator[str]:
    """The files of a build context at ``root``, relative and '/'-separated."""
    rules = ignore_rules(dockerignore)
    for folder, dirs, files in os.walk(root):
        rel_dir = Path(folder).relative_to(root).as_posix()
        prefix = "" if rel_dir == "." else rel_dir + "/"
        dirs[:] = [d for d in dirs if not ignored(prefix + d, rules)]
        for name in files:
            if not ignored(prefix + name, rules):
                yield prefix + name
