"""Applying one command at the start of a step: accepted (it will happen) or refused (nothing
changed, a code and a message say why).

Whether a mission command is allowed is the mission state machine's table
(``MissionState.allows``); this module maps a missing transition to the command's refusal
code and carries out the command's effect on the controllers. Simulation thread only.
"""

from __future__ import annotations

from collections.abc import Callable

from server.sim.fault_inject import FaultInjector
from server.twin import commands as cmd
from server.twin.arm_phase import ArmPlanError
from server.twin.command_ticket import ACCEPTED, CommandResult, refused
from server.twin.control_step import FAR_FROM_PATH_M, REST_SPEED_MPS, ControlStep
from server.twin.faults import FaultLatch
from server.twin.mission_modes import Mode
from server.twin.mission_state import Event, MissionState
from server.twin.placement import Placement
from server.twin.publisher import Publisher

MOTION_COMMANDS = (cmd.StartMission, cmd.ResumeMission, cmd.StartPickup, cmd.SetTeleop)
"""Commands refused with ``fault_active`` while a fault is latched."""


class CommandApplier:
    """Turns each command into its effect on the twin's parts (simulation thread)."""

    def __init__(
        self,
        mission: MissionState,
        control: ControlStep,
        faults: FaultLatch,
        placement: Placement,
        publisher: Publisher,
        injector: FaultInjector,
        reset: Callable[[], None],
    ) -> None:
        self.mission = mission
        self.control = control
        self.faults = faults
        self.placement = placement
        self.publisher = publisher
        self.injector = injector
        self._reset = reset

    def apply(self, command: cmd.Command) -> CommandResult:
        """Apply ``command`` now: ACCEPTED, or a refusal that changed nothing."""
        mission, control = self.mission, self.control
        mode = mission.mode
        if self.faults.active and isinstance(command, MOTION_COMMANDS):
            codes = ", ".join(f.code for f in self.faults.faults)
            return refused("fault_active", f"a fault is latched ({codes}): clear it first")
        match command:
            case cmd.SetPath(waypoints=w, origin=origin):
                control.set_path(w, origin)
            case cmd.SetSpeed(speed_mps=v):
                control.speed_set_mps = v
            case cmd.StartMission():
                if not mission.allows(Event.START):
                    return refused("mission_active", f"a mission is already on (mode {mode.value})")
                refusal = self._start_refusal()
                if refusal is not None:
                    return refusal
                self.publisher.log.clear()  # a new mission: its own telemetry
                control.start_driving(self.placement.sim.time)
                mission.fire(Event.START)
            case cmd.PauseMission():
                if not mission.allows(Event.PAUSE):
                    return refused("not_driving", f"only a driving rover can pause ({mode.value})")
                control.pause()
                mission.fire(Event.PAUSE)
            case cmd.ResumeMission():
                if not mission.allows(Event.RESUME):
                    return refused("not_paused", f"nothing to resume ({mode.value})")
                control.resume()
                mission.fire(Event.RESUME)
            case cmd.StopMission():
                if mode is Mode.TELEOP:
                    control.end_teleop()
                    return ACCEPTED
                if not mission.allows(Event.STOP):
                    return refused("not_active", f"no mission to stop ({mode.value})")
                mission.fire(Event.STOP)
            case cmd.ResetMission():
                self._reset()
            case cmd.StartPickup():
                return self._pickup()
            case cmd.SetTeleop(speed_mps=v, curvature_per_m=k):
                if not mission.allows(Event.TELEOP):
                    return refused("mission_active", f"a mission is {mode.value}: stop it first")
                control.teleop.command(self.placement.sim.time, v, k)
                mission.fire(Event.TELEOP)
            case cmd.ClearFaults():
                self.faults.clear()
            case cmd.InjectFault(kind=kind, duration_s=duration):
                if not self.injector.can_inject(kind):
                    return refused("not_injectable", f"this twin cannot inject {kind!r}")
                self.injector.inject(kind, duration)
        return ACCEPTED

    def _start_refusal(self) -> CommandResult | None:
        """Why a drive cannot start from where the rover is, or None.

        Done at the goal of this path: a new start would "arrive" at once and store an empty
        run (``mission_done``). Farther than ``FAR_FROM_PATH_M`` from the path's start (a new
        path elsewhere, or stopped part-way): the tracker starts at the path's beginning, so
        the rover must be placed there first (``far_from_path``) — unless it stands where a
        placement for this path put it (a scenario's own start pose may lie off the path).
        """
        control = self.control
        if self.mission.mode is Mode.DONE and control.drive_arrived:
            return refused(
                "mission_done",
                "the mission is done at the end of this path; reset to place the rover at its"
                " start and drive it again",
            )
        snap = self.publisher.snapshot
        if snap is None:
            return None
        x, y = snap["x"], snap["y"]
        d = control.distance_to_start_m(x, y)
        placed = self.placement.stands_placed(x, y, control.path_version, FAR_FROM_PATH_M)
        if d > FAR_FROM_PATH_M and not placed:
            return refused(
                "far_from_path",
                f"the rover is {d:.1f} m from the path's start; reset to place it there",
            )
        return None

    def _pickup(self) -> CommandResult:
        """Start the arm phase now, if the rover stands still and the arm is free."""
        mode = self.mission.mode
        snap = self.publisher.snapshot
        moving = snap is not None and abs(snap["v"]) > REST_SPEED_MPS * 10
        if mode in (Mode.DRIVING, Mode.PAUSED) or moving:
            return refused("rover_moving", "the rover must be stopped before the arm moves")
        if mode is Mode.ARM or self.control.arm.scheduler is not None:
            return refused("arm_busy", "the arm has already run in this mission; reset first")
        if self.control.sample_xy is None:
            return refused("no_sample", "this scenario has no sample to pick")
        settling = self.placement.settling_s()
        if settling > 0.0:  # the arm base still moves by a cm: the camera would mislead the IK
            return refused(
                "rover_settling",
                "the rover is settling after its placement; ask again in"
                f" {max(settling, 0.1):.1f} s",
            )
        try:  # the reach check runs before anything moves: a refusal changes nothing
            self.control.start_arm(self.placement.sim.time)
        except ArmPlanError as err:
            return refused("sample_out_of_reach", str(err))
        return ACCEPTED
