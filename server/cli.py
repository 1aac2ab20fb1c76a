"""The command line: ``rovertwin run SCENARIO [--path FILE] [--speed V] [--report|--out DIR]``,
``rovertwin serve [SCENARIO] [--host H] [--port P] [--time-scale S]``,
``rovertwin model SCENARIO --out FILE.xml`` (the compiled MJCF of what is simulated),
``rovertwin campaign SPEC [--out DIR] [--workers N] [--scheduler ADDRESS] [--resume]`` and
``rovertwin campaign-report DIR``.

Bad input (unknown scenario, unreadable path file, out-of-range speed) is one line on stderr
and exit code 2; a mission that fails exits 1; success exits 0.
"""

from __future__ import annotations

import os

if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "osmesa")  # offscreen video; before mujoco is imported

import argparse
import dataclasses
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from tqdm import tqdm

from server.config.scenario import MissionSettings
from server.config.scenario_loader import ScenarioError, load_scenario
from server.config.settings import MAX_CAMPAIGN_WORKERS, SettingsError
from server.control.drive_controller import STOPPED_SPEED_MPS
from server.path_files import PathError, load_path_file
from server.report.video import StateRecorder, VideoUnavailableError, render_video
from server.session.report_folder import write_report
from server.session.runner import HeadlessResult, run_headless
from server.sim.rover_sim import RoverSim
from server.sim.stl_grid import TerrainError
from server.twin.arm_phase import ArmPlanError
from server.twin.commands import SetSpeed
from server.twin.inputs import InputRefusedError, speed_setpoint
from server.twin.mission_setup import load_grid, loop_gains
from server.twin.twin import Twin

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
    if not math.isfinite(value) or value < STOPPED_SPEED_MPS:
        # Slower, the rover counts as standing: the run would only wait for its time limit.
        raise argparse.ArgumentTypeError(
            f"must be a finite speed >= {STOPPED_SPEED_MPS:g} m/s (slower counts as"
            f" standing), got {text!r}"
        )
    return value


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2) instead of a usage block."""

    def error(self, message: str) -> NoReturn:
        name = self.prog.split()[0]
        self.exit(EXIT_BAD_INPUT, f"{name}: error: {message} (see {self.prog} --help)\n")


def _xy(text: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        x, y = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y in metres, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return x, y


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="rovertwin", description="A digital twin of a Mars rover (MuJoCo).")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="run a mission headless, as fast as possible, with a report")
    run.add_argument("scenario", help="scenario name (path1, path2) or a .toml file")
    run.add_argument("--path", help="desired path: CSV, JSON or FILE.mat[:STRUCT]")
    run.add_argument("--speed", type=_speed, help="chassis speed [m/s] (default: the scenario's)")
    run.add_argument(
        "--report",
        "--out",
        type=Path,
        metavar="DIR",
        help="report folder (default: reports/NAME-TIME); --out is the same, as in campaign",
    )
    run.add_argument("--sample", type=_xy, help="sample position X,Y [m] (default: the scenario's)")
    run.add_argument(
        "--drive-only",
        action="store_true",
        help='end the mission at the goal, no pick (the scenario\'s mission.kind = "drive")',
    )
    run.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    run.add_argument("--no-video", action="store_true", help="skip the mission.mp4 animation")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    model = sub.add_parser(
        "model", help="write the scenario's MuJoCo model (MJCF) to open in MuJoCo's viewer"
    )
    model.add_argument("scenario", help="scenario name (path1, path2) or a .toml file")
    model.add_argument("--out", type=Path, required=True, help="the MJCF file to write")
    serve = sub.add_parser("serve", help="serve the twin in real time over HTTP (REST + WebSocket)")
    serve.add_argument("scenario", nargs="?", help="scenario name or a .toml file (default: path1)")
    serve.add_argument("--host", help="interface to listen on (default: 127.0.0.1)")
    serve.add_argument("--port", help="TCP port (default: 8000)")
    serve.add_argument(
        "--time-scale", help="simulated seconds per wall second, in (0, 100] (default: 1.0)"
    )
    campaign = sub.add_parser(
        "campaign", help="run a campaign (Monte Carlo study or sweep of missions) on Dask"
    )
    campaign.add_argument("spec", type=Path, help="campaign spec (.toml, or .json)")
    campaign.add_argument("--out", type=Path, help="results folder (default: campaigns-out/NAME)")
    campaign.add_argument(
        "--workers",
        type=_count,
        help="local worker processes, at most one per run (default: cores - 1; 0: in this"
        " process, one by one)",
    )
    campaign.add_argument(
        "--scheduler", help="a Dask scheduler tcp://HOST:PORT (default: $ROVERTWIN_DASK_SCHEDULER)"
    )
    campaign.add_argument("--resume", action="store_true", help="skip the runs already in --out")
    campaign.add_argument("--quiet", action="store_true", help="no progress bar")
    report = sub.add_parser("campaign-report", help="redraw a campaign folder's tables and figures")
    report.add_argument("dir", type=Path, help="the campaign's results folder")
    return parser


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= value <= MAX_CAMPAIGN_WORKERS:
        raise argparse.ArgumentTypeError(f"must be in 0..{MAX_CAMPAIGN_WORKERS}, got {text!r}")
    return value


def _campaign(args: argparse.Namespace) -> int:
    """``rovertwin campaign``: exit 0 when every run finished (whatever its outcome)."""
    from server.campaign import ClusterError, ResultsError, SpecError, load_spec, run_campaign

    try:
        spec = load_spec(args.spec)
    except SpecError as err:
        raise InputError(f"{args.spec}: {err.message}") from None
    out: Path = args.out or Path("campaigns-out") / spec.name
    try:
        outcome = run_campaign(
            spec,
            out,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            progress=not args.quiet,
        )
    except ResultsError as err:
        raise InputError(err.message) from None
    except ClusterError as err:
        raise InputError(str(err)) from None
    except OSError as err:
        raise InputError(f"cannot reach the scheduler or write {out}: {err}") from None
    s = outcome.summary
    lo, hi = s["success_rate_ci95"]
    rate = s["success_rate"]
    print(
        f"{spec.name}: {s['succeeded']}/{s['runs']} succeeded"
        + (
            f" ({100 * rate:.1f} %, 95 % CI {100 * lo:.1f}-{100 * hi:.1f} %)"
            if rate is not None
            else ""
        )
        + f"; {_plural(outcome.executed, 'run')} now on {_plural(s['workers'], 'worker')}"
        + f" in {s['wall_time_s']:.1f} s"
    )
    for reason, n in s["failures"].items():
        print(f"  {n} x {reason}")
    print(f"results in {out}")
    return EXIT_OK


def _plural(n: int, noun: str) -> str:
    """``1 run``, ``2 runs``, ``0 runs``."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def _campaign_report(args: argparse.Namespace) -> int:
    from server.campaign import redraw

    if not (args.dir / "spec.json").is_file():
        raise InputError(f"{args.dir}: not a campaign folder (no spec.json)")
    for path in redraw(args.dir):
        print(path)
    return EXIT_OK


def _run(args: argparse.Namespace) -> int:
    try:
        scenario = load_scenario(args.scenario)
        if args.drive_only:
            scenario = dataclasses.replace(scenario, mission=MissionSettings("drive"))
        waypoints = load_path_file(args.path) if args.path else None
        speed = None if args.speed is None else speed_setpoint(args.speed, scenario)
        twin = Twin(scenario, waypoints, sample_xy=args.sample)
    except InputRefusedError as err:
        shown = f"--speed: {err.message}" if err.field == "speed_mps" else err.message
        raise InputError(shown) from None
    except (ScenarioError, PathError, TerrainError, ArmPlanError) as err:
        raise InputError(str(err)) from None
    if speed is not None:
        twin.submit(SetSpeed(speed))
    stamp = time.strftime("%Y%m%d-%H%M%S")
    out_dir: Path = args.report or Path("reports") / f"{scenario.name}-{stamp}"
    _check_report_folder(out_dir)
    recorder = None if args.no_video else StateRecorder()
    result = _run_with_progress(twin, speed, quiet=args.quiet, recorder=recorder)
    metrics = write_report(out_dir, twin, result, plots=not args.no_plots)
    if recorder is not None:
        _video(twin, recorder, out_dir, quiet=args.quiet)
    _summary(metrics, out_dir)
    return EXIT_OK if metrics["mission_success"] else EXIT_MISSION_FAILED


def _model(args: argparse.Namespace) -> int:
    """``rovertwin model``: terrain, rover, arm, sample, actuators and sensors as MJCF."""
    try:
        scenario = load_scenario(args.scenario)
        grid = load_grid(scenario)
    except (ScenarioError, TerrainError) as err:
        raise InputError(str(err)) from None
    out: Path = args.out
    if out.suffix.lower() != ".xml":
        raise InputError(f"--out must name an .xml file, got {out.name!r}")
    if not out.parent.is_dir():
        raise InputError(f"--out: no folder {out.parent}")
    sim = RoverSim(
        grid,
        scenario.rover,
        scenario.dynamics,
        scenario.physics,
        scenario.arm_geometry,
        scenario.sample,
        scenario.motors,
        loop_gains(scenario),
    )
    out.write_text(sim.spec.to_xml(), encoding="utf-8")
    print(f"model written to {out} ({sim.model.nbody} bodies, {sim.model.nu} controls)")
    return EXIT_OK


def _check_report_folder(out_dir: Path) -> None:
    """Make the report folder now, before the mission runs, so that a name that cannot be a
    folder (an existing file, an unwritable place) fails in one line, not after the run."""
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"--report {out_dir}: exists and is not a folder")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(f"--report {out_dir}: cannot be made ({err.strerror or err})") from None
    if not os.access(out_dir, os.W_OK | os.X_OK):
        raise InputError(f"--report {out_dir}: is not writable")


def _video(twin: Twin, recorder: StateRecorder, out_dir: Path, *, quiet: bool) -> None:
    """Render mission.mp4 (a progress bar in frames); a machine without offscreen GL gets a
    warning, not a failure."""
    try:
        with tqdm(
            total=len(recorder.states),
            unit="frame",
            disable=quiet,
            file=sys.stderr,
            desc="mission.mp4",
            leave=False,
        ) as bar:
            render_video(
                twin.sim.model,
                recorder.states,
                out_dir / "mission.mp4",
                twin.sim.ids.chassis_body,
                float(twin.log.rows[0, twin.layout.index["yaw"]]) if len(twin.log) else 0.0,
                on_frame=bar.update,
            )
    except VideoUnavailableError as err:
        print(f"rovertwin: warning: no video: {err}", file=sys.stderr)


def _run_with_progress(
    twin: Twin, speed: float | None, *, quiet: bool, recorder: StateRecorder | None
) -> HeadlessResult:
    """Run headless with a progress bar in simulated seconds (estimated from the path)."""
    v = speed if speed is not None else twin.scenario.drive.speed_mps
    arm_phase_s = 70.0 if twin.sample_xy is not None else 0.0  # the seed's ~13 segments
    estimate = twin.drive.pursuit.length_m / max(v, STOPPED_SPEED_MPS) + 5.0 + arm_phase_s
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

        def record(tw: Twin) -> None:
            assert recorder is not None
            recorder.maybe_record(tw.sim.time, tw.sim.data.qpos)

        return run_headless(
            twin, on_progress=progress, on_step=record if recorder is not None else None
        )


def _summary(metrics: dict[str, object], out_dir: Path) -> None:
    keys = (
        "final_mode",
        "mission_success",
        "sample_stored",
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


def _serve(args: argparse.Namespace) -> int:
    """``rovertwin serve``: the twin in real time behind the REST API (one uvicorn worker)."""
    from server.serve import serve

    try:
        return serve(
            {
                "scenario": args.scenario,
                "host": args.host,
                "port": args.port,
                "time_scale": args.time_scale,
            }
        )
    except (SettingsError, ScenarioError) as err:
        raise InputError(str(err)) from None


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rovertwin`` console script."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as stop:  # argparse: --help (0) or a usage error (2)
        return stop.code if isinstance(stop.code, int) else EXIT_BAD_INPUT
    try:
        if args.command == "run":
            return _run(args)
        if args.command == "serve":
            return _serve(args)
        if args.command == "model":
            return _model(args)
        if args.command == "campaign":
            return _campaign(args)
        if args.command == "campaign-report":
            return _campaign_report(args)
    except InputError as err:
        print(f"rovertwin: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("rovertwin: interrupted", file=sys.stderr)
        return 130
    return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
