"""The twin: one clock, one writer, commands in, snapshots out.

Only the thread that calls ``step`` touches MuJoCo and the controllers. Other threads call
``submit`` (a typed command, applied at the start of the next step) or read ``snapshot``
(an immutable object replaced atomically). The step order is fixed::

    drain commands → sense → mission → pure pursuit → Ackermann (or teleop) → safety gate
    (limits on the setpoints) → PID → safety gate (torques) → actuate → record → physics
    substeps (each checked for divergence) → save or restore the good state → publish

Faults (``server.faults``) are latched here and hold the rover; see ``_latch``.
"""

from __future__ import annotations

import queue
import time
from collections.abc import Mapping
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from server import commands as cmd
from server.arm_phase import ArmPhase, ArmPlanError, ArmStep
from server.command_ticket import ACCEPTED, CommandResult, CommandTicket, refused
from server.control.arm_ik import ArmKinematics
from server.control.arm_scheduler import MODE_OFF
from server.control.drive_controller import DriveController, DriveOutput
from server.faults import CONTROLLER_ERROR, SIM_DIVERGED, FaultLatch
from server.frame_writer import FrameWriter
from server.mission_modes import Mode
from server.mission_setup import (
    N_CORNERS,
    N_WHEELS,
    check_on_terrain,
    check_sample_on_terrain,
    drive_config,
    joint_servo,
    load_grid,
    start_pose,
)
from server.path_files import load_path_file
from server.progress_watch import FAILED_TO_MAKE_PROGRESS, MIN_PROGRESS_M, WINDOW_S, ProgressWatch
from server.safety_gate import Geofence, SafetyGate
from server.scenario import Scenario
from server.sim import fault_inject
from server.sim.arm_model import ARM_NAMES, arm_mjcf_xml
from server.sim.rover_sim import ArmReading, RoverSense, RoverSim
from server.sim.terrain import HeightGrid
from server.snapshot import Snapshot
from server.telemetry import MISSION_COLUMNS, PHASES, FrameLayout, TelemetryLog
from server.teleop import Teleop

REST_SPEED_MPS = 0.002
REST_YAW_RATE = 0.002
"""Below these [m/s, rad/s] the rover counts as standing still."""
REST_TIME_S = 1.0
"""How long the rover must stand still at the goal before the arm phase starts [s]."""

_NO_WARNINGS: Mapping[str, int] = MappingProxyType({})

N_MOTORS_ROVER = N_WHEELS + N_CORNERS
_LOGGED_MODES = frozenset({Mode.DRIVING, Mode.PAUSED, Mode.ARM})
"""The log keeps the current mission: rows while it is active, and the row where it ended."""
"""Motor order: drive wheels, steered corners, then the arm joints."""

MOTION_COMMANDS = (cmd.StartMission, cmd.ResumeMission, cmd.StartPickup, cmd.SetTeleop)
"""Commands refused with ``fault_active`` while a fault is latched."""
MAX_BLOCK_S = 5.0
"""Longest injected stall of the loop [s, wall clock]."""

_PHASE_OF_MODE = {
    Mode.IDLE: PHASES.index("idle"),
    Mode.DRIVING: PHASES.index("driving"),
    Mode.TELEOP: PHASES.index("driving"),
    Mode.PAUSED: PHASES.index("driving"),
    Mode.ARM: PHASES.index("arm"),
    Mode.DONE: PHASES.index("done"),
    Mode.FAILED: PHASES.index("failed"),
}


class Twin:
    """The rover twin for one scenario; see the module docstring for the threading rules."""

    def __init__(
        self,
        scenario: Scenario,
        waypoints: NDArray[np.float64] | None = None,
        grid: HeightGrid | None = None,
        sample_xy: tuple[float, float] | None = None,
    ) -> None:
        self.scenario = scenario
        self.grid = grid or load_grid(scenario)
        self._path_from_user = waypoints is not None
        path = load_path_file(scenario.path_file) if waypoints is None else waypoints
        check_on_terrain(path, self.grid)
        self.sim = RoverSim(
            self.grid,
            scenario.rover,
            scenario.dynamics,
            scenario.physics,
            scenario.arm_geometry,
            scenario.sample,
        )
        self.sample_xy = sample_xy or scenario.sample_xy
        if self.sample_xy is not None:
            check_sample_on_terrain(self.sample_xy, self.grid)
        self.dt = scenario.physics.control_period_s
        self.kinematics = ArmKinematics.from_mjcf_xml(
            arm_mjcf_xml(scenario.arm_geometry), ARM_NAMES.ee_site
        )
        self.arm = ArmPhase(self.kinematics, scenario.arm, self.dt)
        self.arm_home_q = self._solve_home()
        self.sim.arm_home_q = self.arm_home_q
        self._arm_hold = self.arm_home_q.copy()
        self._arm_step: ArmStep | None = None
        self._logged_last = False
        self._zero6 = np.zeros(6)
        self._arm_qd_cmd = self._zero6
        self._still_since: float | None = None
        self.drive_arrived = False
        self._torque_limits = self.sim.torque_limits
        self.servo = joint_servo(scenario, self._torque_limits, self.dt)
        n = len(self._torque_limits)
        self._err, self._rate, self._ff = np.zeros(n), np.zeros(n), np.zeros(n)
        self.drive = DriveController(drive_config(scenario), path, self.dt)
        self.layout = FrameLayout(MISSION_COLUMNS)
        self.log = TelemetryLog(self.layout)
        self._frame = self.layout.new_frame()
        self._commands: queue.SimpleQueue[CommandTicket] = queue.SimpleQueue()
        self._path = path.copy()
        self._path.flags.writeable = False
        self._path_version = 1
        self._v_set = scenario.drive.speed_mps
        self._mode = Mode.IDLE
        self._t0 = 0.0
        self._failure: str | None = None
        self.faults = FaultLatch()
        self.gate = SafetyGate(
            scenario.drive.max_speed_mps,
            scenario.rover.max_steer_rad,
            scenario.rover.wheel_radius_m,
            self._torque_limits,
            Geofence(self.grid, scenario.rover),
        )
        self.teleop = Teleop(scenario.rover, self.dt)
        self.progress = ProgressWatch()
        self._inject: set[str] = set()
        self._block_s = 0.0
        self._warnings: dict[str, int] = {}
        self._last: DriveOutput | None = None
        self._seq = 0
        self._writer = FrameWriter(self.layout)
        self._place_at_start()
        self._publish_placed()

    # -- the public surface ----------------------------------------------------------------
    def submit(self, command: cmd.Command) -> CommandTicket:
        """Queue a command (any thread); it takes effect at the start of the next step.

        The ticket tells, once applied, whether it was accepted or refused (and why).
        """
        ticket = CommandTicket(command)
        self._commands.put(ticket)
        return ticket

    @property
    def snapshot(self) -> Snapshot:
        """The latest published state (any thread)."""
        return self._snapshot

    @property
    def mode(self) -> Mode:
        """The mission mode (simulation thread)."""
        return self._mode

    @property
    def path(self) -> NDArray[np.float64]:
        """The desired path (read-only)."""
        return self._path

    @property
    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far in this run (name → count)."""
        return dict(self._warnings)

    @property
    def failure_reason(self) -> str | None:
        """Why the mission failed, if it did."""
        return self._failure

    def sample_stored(self) -> bool:
        """The sample is welded in the bin, within its release distance of the drop point."""
        a = self.sim.arm_reading()
        return a.stored and a.sample_to_storage_m <= self.scenario.arm.release_distance_m

    def mission_timeout_s(self) -> float:
        """The mission's time limit [s]: the scenario's, or 60 s + 3 × length / speed."""
        if self.scenario.drive.timeout_s > 0:
            return self.scenario.drive.timeout_s
        return 60.0 + 3.0 * self.drive.pursuit.length_m / max(self._v_set, 0.05)

    # -- one control step ------------------------------------------------------------------
    def step(self) -> None:
        """Advance the twin by one control period (simulation thread only)."""
        self._drain_commands()
        s, a = self.sim.read()
        moving = self._mode is Mode.TELEOP or self._mode is Mode.DRIVING
        parked = not moving or self._still_since is not None
        if parked:
            self.arm.observe(a.camera_pos)  # the camera looks once the rover stands still
        try:
            if "controller_exception" in self._inject:
                self._inject.discard("controller_exception")
                raise RuntimeError("injected controller fault")
            self._control(s)
            self._arm_control(s.t, a)
            self.gate.limit_setpoints(self.drive.omega_cmd, self.drive.steer_cmd)
            tau = self._servo_torques(s, a)
        except Exception as err:  # a controller bug: latch it, hold the rover, keep stepping
            self._latch(
                CONTROLLER_ERROR,
                f"the controller raised {type(err).__name__}",
                s.t,
                {"exception": type(err).__name__, "text": str(err)[:200]},
            )
            tau = self._hold_torques(s, a)
        tau, bad = self.gate.torques(tau)
        if bad:
            self._latch(CONTROLLER_ERROR, "non-finite torque command", s.t, None)
        self.sim.set_parked(parked or self.gate.hold)
        self.sim.actuate(tau)
        self._inject_into_physics()
        self._record(s, a, tau)
        t_before = self.sim.time
        diverged = self.sim.advance()
        self._note_warnings()
        if diverged is None:
            self.sim.states.save()
        else:
            restored = self.sim.restore_good()
            diverged["restored_time_s"] = restored
            diverged["diverged_at_s"] = t_before
            self._latch(
                SIM_DIVERGED,
                "the physics diverged; the last good state was restored",
                t_before,
                diverged,
            )
        self._snapshot = self._make_snapshot()

    def _inject_into_physics(self) -> None:
        """Injected faults that act on the physics of this period (tests only)."""
        if not self._inject:
            return
        if "force" in self._inject:
            fault_inject.push_chassis(self.sim)
        if "nan_control" in self._inject:
            fault_inject.corrupt_controls(self.sim)
        self._inject.difference_update(("force", "nan_control"))

    def _hold_torques(self, s: RoverSense, a: ArmReading) -> NDArray[np.float64]:
        """Torques that hold the rover (brakes, steering and arm kept); zeros if even the
        servo fails."""
        self.drive.hold()
        self._arm_qd_cmd = self._zero6
        try:
            return self._servo_torques(s, a)
        except Exception:
            return np.zeros(len(self._torque_limits))

    def _latch(
        self, code: str, message: str, t: float, details: Mapping[str, object] | None
    ) -> None:
        """Latch a fault and hold: a drive pauses, teleop ends, an arm phase fails."""
        self.faults.latch(code, message, t, details)  # type: ignore[arg-type]
        self.gate.hold = True
        self.drive.hold()
        if self._mode is Mode.DRIVING:
            self._mode = Mode.PAUSED
            self.drive.profile.reset()
            self.drive.speed_filter.reset()
        elif self._mode is Mode.TELEOP:
            self._end_teleop()
        elif self._mode is Mode.ARM:
            self._fail(f"{code}: {message}")

    def _control(self, s: RoverSense) -> None:
        """Mission logic, the drive controller or teleop: the wheels' and corners' setpoints."""
        mode = self._mode
        direction = 0.0
        if mode is Mode.DRIVING:
            direction = 1.0
        elif mode is Mode.TELEOP:
            direction = self.teleop.speed_mps or self.teleop.v_cmd
        v_limit = self.gate.update(s.x, s.y, s.yaw, direction)
        self.gate.hold = self.faults.active
        if self.gate.hold:
            self.drive.hold()
        elif mode is Mode.TELEOP:
            self._teleop_control(s, v_limit)
        elif mode is Mode.DRIVING and self._still_since is not None:
            self._come_to_rest(s)
        elif mode is Mode.DRIVING:
            self._drive_control(s, v_limit)
        else:
            self.drive.hold()

    def _drive_control(self, s: RoverSense, v_limit: float) -> None:
        v_set = min(self._v_set, v_limit)
        out = self.drive.step(s.t - self._t0, (s.x, s.y, s.yaw), s.v, v_set)
        self._last = out
        if out.arrived:
            self._still_since = s.t
            self.drive_arrived = True
        elif s.t - self._t0 > self.mission_timeout_s():
            self._fail("timeout: the rover did not reach the end of the path in time")
        elif self._v_set < 0.05:
            self.progress.reset()  # asked to stand: not stuck
        elif self.progress.stuck(s.t, s.x, s.y):
            self._fail(
                f"{FAILED_TO_MAKE_PROGRESS}: less than {MIN_PROGRESS_M:g} m of progress"
                f" in {WINDOW_S:g} s"
            )

    def _teleop_control(self, s: RoverSense, v_limit: float) -> None:
        """Teleop setpoints; once the deadman expired and the rover stands, teleop ends."""
        tele = self.teleop
        if tele.expired(s.t):
            self.gate.hold = True
            if abs(s.v) < REST_SPEED_MPS * 10:
                self._end_teleop()
        steer, omega = tele.step(s.t, v_limit)
        self.drive.steer_cmd[:] = steer
        self.drive.omega_cmd[:] = omega

    def _end_teleop(self) -> None:
        self.teleop.reset()
        self.drive.hold()
        self._mode = Mode.IDLE

    def _come_to_rest(self, s: RoverSense) -> None:
        """At the goal: brake until the rover has stood still for REST_TIME_S, then the arm.

        The camera must see the sample from where the arm base will stay: planning while the
        rover still rolls (the seed's "at goal" allows up to 0.05 m/s) would miss it by cm.
        """
        assert self._still_since is not None
        if abs(s.v) > REST_SPEED_MPS or abs(s.yaw_rate) > REST_YAW_RATE:
            self._still_since = s.t
        elif s.t - self._still_since >= REST_TIME_S:
            self._still_since = None
            if self.sample_xy is None:
                self._mode = Mode.DONE  # nothing to pick: the mission ends at the goal
            else:
                self._begin_arm(s.t)
        self.drive.hold()

    def _solve_home(self) -> NDArray[np.float64]:
        """Joint angles of the stowed (home) pose, by IK from the scenario's seed."""
        home = self.scenario.arm.home
        result = self.kinematics.solve(
            np.asarray(home.pos), np.asarray(home.quat), np.asarray(self.scenario.arm.home_seed_rad)
        )
        if not result.converged:
            raise ArmPlanError(f"the arm's home waypoint cannot be reached: {result.reason}")
        return result.q

    def _begin_arm(self, t: float) -> None:
        """Sense, plan and start the arm phase; an unreachable sample fails the mission."""
        a = self.sim.arm_reading()
        try:
            self.arm.start(t, a.q, a.up)
        except ArmPlanError as err:
            self._fail(str(err))
            return
        self._mode = Mode.ARM

    def _arm_control(self, t: float, a: ArmReading) -> None:
        """Arm setpoints: the scheduler's in mode ARM, else hold where the arm was left."""
        if self._mode is not Mode.ARM:
            self._arm_qd_cmd = self._zero6
            return
        step = self.arm.step(t, a)
        self._arm_step = step
        if step.engage_grasp:
            self.sim.engage_grasp()
        if step.release_to_storage:
            self.sim.store_sample()
        if step.command.finished:
            self._mode = Mode.DONE
        elif step.command.failed:
            self._fail(step.command.failure_reason or "the arm phase failed")
        self._arm_hold = step.command.q_cmd
        self._arm_qd_cmd = step.command.qd_cmd

    def _servo_torques(self, s: RoverSense, a: ArmReading) -> NDArray[np.float64]:
        """Every motor's PID on its setpoint: wheel speeds, corner angles, arm joints [N·m]."""
        e, r, ff = self._err, self._rate, self._ff
        np.subtract(self.drive.omega_cmd, s.omega, out=e[:N_WHEELS])
        np.subtract(self.drive.steer_cmd, s.steer, out=e[N_WHEELS:N_MOTORS_ROVER])
        np.negative(s.steer_rate, out=r[N_WHEELS:N_MOTORS_ROVER])
        np.subtract(self._arm_hold, a.q, out=e[N_MOTORS_ROVER:])
        np.subtract(self._arm_qd_cmd, a.qd, out=r[N_MOTORS_ROVER:])
        ff[N_MOTORS_ROVER:] = a.bias
        return self.servo.torques(e, r, ff)

    # -- commands --------------------------------------------------------------------------
    def _drain_commands(self) -> None:
        while True:
            try:
                ticket = self._commands.get_nowait()
            except queue.Empty:
                break
            ticket.complete(self._apply(ticket.command))
        if self._block_s > 0.0:  # an injected stall, after its ticket was answered
            time.sleep(self._block_s)
            self._block_s = 0.0

    def _apply(self, command: cmd.Command) -> CommandResult:
        mode = self._mode
        if self.faults.active and isinstance(command, MOTION_COMMANDS):
            codes = ", ".join(f.code for f in self.faults.faults)
            return refused("fault_active", f"a fault is latched ({codes}): clear it first")
        match command:
            case cmd.SetPath(waypoints=w):
                self._path = w.copy()
                self._path.flags.writeable = False
                self._path_version += 1
                self.drive.set_path(self._path)
            case cmd.SetSpeed(speed_mps=v):
                self._v_set = v
            case cmd.StartMission():
                if mode not in (Mode.IDLE, Mode.DONE, Mode.FAILED, Mode.TELEOP):
                    return refused("mission_active", f"a mission is already {mode.value}")
                self.teleop.reset()
                self._start_driving()
            case cmd.PauseMission():
                if mode is not Mode.DRIVING:
                    return refused("not_driving", f"only a driving rover can pause ({mode.value})")
                self._mode = Mode.PAUSED
                self.drive.profile.reset()
                self.drive.speed_filter.reset()
            case cmd.ResumeMission():
                if mode is not Mode.PAUSED:
                    return refused("not_paused", f"nothing to resume ({mode.value})")
                self._mode = Mode.DRIVING
                self.progress.reset()
            case cmd.StopMission():
                if mode is Mode.TELEOP:
                    self._end_teleop()
                    return ACCEPTED
                if mode not in (Mode.DRIVING, Mode.PAUSED, Mode.ARM):
                    return refused("not_active", f"no mission to stop ({mode.value})")
                self._mode = Mode.IDLE
            case cmd.ResetMission():
                self._place_at_start()
            case cmd.StartPickup():
                return self._request_pickup()
            case cmd.SetTeleop(speed_mps=v, curvature_per_m=k):
                if mode in (Mode.DRIVING, Mode.PAUSED, Mode.ARM):
                    return refused("mission_active", f"a mission is {mode.value}: stop it first")
                self.teleop.command(self.sim.time, v, k)
                self._mode = Mode.TELEOP
            case cmd.ClearFaults():
                self.faults.clear()
                self.gate.hold = False
            case cmd.InjectFault(kind=kind, duration_s=duration):
                self._inject_fault(kind, duration)
        return ACCEPTED

    def _inject_fault(self, kind: str, duration_s: float) -> None:
        """Arm an injected fault (tests only; the server refuses these unless enabled)."""
        if kind == "block_loop":
            self._block_s = min(max(duration_s, 0.0), MAX_BLOCK_S)
        elif kind == "lock_wheels":
            fault_inject.lock_wheels(self.sim)
        elif kind in cmd.FAULT_KINDS:
            self._inject.add(kind)

    def _start_driving(self) -> None:
        self.log.clear()  # a new mission: its own telemetry
        self._mode = Mode.DRIVING
        self._t0 = self.sim.time
        self._failure = None
        self.drive_arrived = False
        self._still_since = None
        self.drive.reset()
        self.servo.reset()
        self.progress.reset()

    def _request_pickup(self) -> CommandResult:
        """Start the arm phase now, if the rover stands still and the arm is free."""
        snap = self._snapshot
        if self._mode in (Mode.DRIVING, Mode.PAUSED) or abs(snap["v"]) > REST_SPEED_MPS * 10:
            return refused("rover_moving", "the rover must be stopped before the arm moves")
        if self._mode is Mode.ARM or self.arm.scheduler is not None:
            return refused("arm_busy", "the arm has already run in this mission; reset first")
        if self.sample_xy is None:
            return refused("no_sample", "this scenario has no sample to pick")
        self._begin_arm(self.sim.time)
        return ACCEPTED

    def _place_at_start(self) -> None:
        x, y, yaw = start_pose(self.scenario, self._path, self._path_from_user)
        self.sim.place(x, y, yaw, self.sample_xy)
        self.arm = ArmPhase(self.kinematics, self.scenario.arm, self.dt)
        self.servo.reset()
        self._arm_hold = self.arm_home_q.copy()
        self._arm_step = None
        self._still_since = None
        self.drive_arrived = False
        """The drive ended at the goal of the current path (the arm phase may follow)."""
        self.drive.reset()
        self.teleop.reset()
        self.progress.reset()
        self.log.clear()
        self._mode = Mode.IDLE
        self._failure = None
        self._last = None
        self._warnings = {}

    def _fail(self, reason: str) -> None:
        self._mode = Mode.FAILED
        self._failure = reason

    def _note_warnings(self) -> None:
        new = self.sim.new_warnings()
        for name, count in new.items():
            self._warnings[name] = self._warnings.get(name, 0) + count

    # -- telemetry -------------------------------------------------------------------------
    def _record(self, s: RoverSense, a: ArmReading, tau: NDArray[np.float64]) -> None:
        step = self._arm_step
        o = self._last
        self._writer.write(
            self._frame,
            s,
            a,
            tau,
            phase=_PHASE_OF_MODE[self._mode],
            drive=o,
            v_cmd=self._v_cmd(o),
            steer_cmd=self.drive.steer_cmd,
            omega_cmd=self.drive.omega_cmd,
            q_cmd=self._arm_hold if step is None else step.command.q_cmd,
            arm_mode=MODE_OFF if step is None else step.command.mode,
        )
        if self._mode in _LOGGED_MODES or self._logged_last:
            self.log.append(self._frame)  # the current mission, and the row where it ended
        self._logged_last = self._mode in _LOGGED_MODES

    def _v_cmd(self, o: DriveOutput | None) -> float:
        """The chassis speed command of this step [m/s] (the telemetry's ``v_cmd``)."""
        if self.gate.hold:
            return 0.0
        if self._mode is Mode.TELEOP:
            return self.teleop.v_cmd
        return o.v_cmd if o is not None and self._mode is Mode.DRIVING else 0.0

    def _publish_placed(self) -> None:
        """The first snapshot: the settled rover as placed, before any control step."""
        s, a = self.sim.read()
        self._record(s, a, np.zeros(len(self._torque_limits)))
        self._snapshot = self._make_snapshot()

    def _make_snapshot(self) -> Snapshot:
        frame = self._frame.copy()
        frame.flags.writeable = False
        self._seq += 1
        return Snapshot(
            seq=self._seq,
            t=self.sim.time,
            mode=self._mode,
            frame=frame,
            layout=self.layout,
            path=self._path,
            path_version=self._path_version,
            speed_set_mps=self._v_set,
            faults=self.faults.faults,
            warnings=dict(self._warnings) if self._warnings else _NO_WARNINGS,
            failure_reason=self._failure,
            speed_limit_mps=self.gate.speed_limit_mps,
            edge_distance_m=self.gate.edge_distance_m,
            held=self.gate.hold,
        )
