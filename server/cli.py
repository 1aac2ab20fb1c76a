"""The command line: ``rovertwin run SCENARIO [--path FILE] [--speed V] [--report DIR]``.

Bad input (unknown scenario, unreadable path file, out-of-range speed) is one line on stderr
and exit code 2; a mission that fails exits 1; success exits 0.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from tqdm import tqdm

from server.commands import SetSpeed
from server.mission_modes import Mode
from server.path_files import PathError, load_path_file
from server.report.writer import write_report
from server.runner import HeadlessResult, run_headless
from server.scenario import ScenarioError, load_scenario
from server.sim.terrain import TerrainError
from server.twin import Twin

EXIT_OK = 0
EXIT_MISSION_FAILED = 1
EXIT_BAD_INPUT = 2


class InputError(Exception):
    """A user mistake: reported as one line, exit code 2."""


def _speed(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"must be a finite speed >= 0 m/s, got {text!r}")
    return value


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2) instead of a usage block."""

    def error(self, message: str) -> NoReturn:
        name = self.prog.split()[0]
        self.exit(EXIT_BAD_INPUT, f"{name}: error: {message} (see {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="rovertwin", description="A digital twin of a Mars rover (MuJoCo).")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="run a mission headless, as fast as possible, with a report")
    run.add_argument("scenario", help="scenario name (path1, path2) or a .toml file")
    run.add_argument("--path", help="desired path: CSV, JSON or FILE.mat[:STRUCT]")
    run.add_argument("--speed", type=_speed, help="chassis speed [m/s] (default: the scenario's)")
    run.add_argument("--report", type=Path, help="report folder (default: reports/NAME-TIME)")
    run.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def _run(args: argparse.Namespace) -> int:
    try:
        scenario = load_scenario(args.scenario)
        waypoints = load_path_file(args.path) if args.path else None
        if args.speed is not None and args.speed > scenario.drive.max_speed_mps:
            raise InputError(
                f"--speed {args.speed:g} exceeds the scenario's max "
                f"{scenario.drive.max_speed_mps:g} m/s"
            )
        twin = Twin(scenario, waypoints)
    except (ScenarioError, PathError, TerrainError) as err:
        raise InputError(str(err)) from None
    if args.speed is not None:
        twin.submit(SetSpeed(args.speed))
    stamp = time.strftime("%Y%m%d-%H%M%S")
    out_dir: Path = args.report or Path("reports") / f"{scenario.name}-{stamp}"
    result = _run_with_progress(twin, args.speed, quiet=args.quiet)
    metrics = write_report(out_dir, twin, result, plots=not args.no_plots)
    _summary(metrics, out_dir)
    return EXIT_OK if result.mode is Mode.DONE and metrics["reached_goal"] else EXIT_MISSION_FAILED


def _run_with_progress(twin: Twin, speed: float | None, *, quiet: bool) -> HeadlessResult:
    """Run headless with a progress bar in simulated seconds (estimated from the path)."""
    v = speed if speed is not None else twin.scenario.drive.speed_mps
    estimate = twin.drive.pursuit.length_m / max(v, 0.05) + 5.0
    with tqdm(
        total=round(estimate),
        unit="sim s",
        disable=quiet,
        file=sys.stderr,
        desc=twin.scenario.name,
        leave=False,
    ) as bar:

        def progress(t: float) -> None:
            bar.total = max(bar.total, int(t) + 1)
            bar.update(int(t) - bar.n)

        return run_headless(twin, on_progress=progress)


def _summary(metrics: dict[str, object], out_dir: Path) -> None:
    keys = (
        "final_mode",
        "reached_goal",
        "cross_track_rms_m",
        "cross_track_max_m",
        "final_position_error_m",
        "sim_time_s",
        "wall_time_s",
        "real_time_factor",
    )
    for key in keys:
        value = metrics[key]
        text = f"{value:.3f}" if isinstance(value, float) else str(value)
        print(f"{key:>24}: {text}")
    if metrics.get("failure_reason"):
        print(f"{'failure_reason':>24}: {metrics['failure_reason']}")
    print(f"report written to {out_dir}")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rovertwin`` console script."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as stop:  # argparse: --help (0) or a usage error (2)
        return stop.code if isinstance(stop.code, int) else EXIT_BAD_INPUT
    try:
        if args.command == "run":
            return _run(args)
    except InputError as err:
        print(f"rovertwin: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("rovertwin: interrupted", file=sys.stderr)
        return 130
    return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
