"""The scenario file's schema: one frozen pydantic model per TOML table.

Each key carries its type, default, range and unit (the description's trailing ``[…]``);
angles are in degrees here (keys ending ``_deg``, ``_degps``, ``_degps2``) and become
radians in ``server.config.scenario_loader``. Defaults of values that belong to the rover, the arm
or a control law are read from the dataclass that owns them (one default per fact); the
scenario's own values (drive, terrain, start, sample) have their default here only.
"""

from __future__ import annotations

from pydantic import Field, model_validator

from server.config.arm_schema import ArmTable
from server.config.limits_schema import LimitsTable
from server.config.motor_schema import MotorsTable
from server.config.schema import Section, degree_default, quantity
from server.control.joint_servo import DriveGains
from server.control.speed_profile import SpeedProfileConfig
from server.sim.rover_config import PhysicsConfig, RoverDynamics, RoverGeometry

_ROVER = RoverGeometry()
_DYNAMICS = RoverDynamics()
_PHYSICS = PhysicsConfig()
_PROFILE = SpeedProfileConfig()
_DRIVE_GAINS = DriveGains()


class StartTable(Section):
    """``[start]``: the start pose; a key left out is taken from the path."""

    x_m: float | None = quantity(
        None, "Start x (None: the path's first point) [m]", ge=-1e5, le=1e5
    )
    y_m: float | None = quantity(
        None, "Start y (None: the path's first point) [m]", ge=-1e5, le=1e5
    )
    yaw_deg: float | None = quantity(
        None, "Start heading (None: along the first segment) [deg]", ge=-360.0, le=360.0
    )


class ProfileTable(Section):
    """``[drive.profile]``: the trapezoidal speed profile."""

    accel_mps2: float = quantity(_PROFILE.accel_mps2, "Ramp-up rate [m/s²]", ge=0.01, le=5.0)
    decel_mps2: float = quantity(_PROFILE.decel_mps2, "Ramp-down rate [m/s²]", ge=0.01, le=5.0)
    start_delay_s: float = quantity(
        _PROFILE.start_delay_s, "Time before the rover moves [s]", ge=0.0, le=60.0
    )


class DriveGainsTable(Section):
    """``[drive.gains]``: wheel-speed and steering PID gains."""

    drive_kp: float = quantity(_DRIVE_GAINS.drive_kp, "Wheel P [N·m·s/rad]", ge=0.0, le=1e5)
    drive_ki: float = quantity(_DRIVE_GAINS.drive_ki, "Wheel I [N·m/rad]", ge=0.0, le=1e5)
    drive_kd: float = quantity(_DRIVE_GAINS.drive_kd, "Wheel D [N·m·s²/rad]", ge=0.0, le=1e4)
    steer_kp: float = quantity(_DRIVE_GAINS.steer_kp, "Steering P [N·m/rad]", ge=0.0, le=1e6)
    steer_ki: float = quantity(_DRIVE_GAINS.steer_ki, "Steering I [N·m/(rad·s)]", ge=0.0, le=1e5)
    steer_kd: float = quantity(_DRIVE_GAINS.steer_kd, "Steering D [N·m·s/rad]", ge=0.0, le=1e5)


class DriveTable(Section):
    """``[drive]``: path following."""

    speed_mps: float = quantity(0.3, "Chassis speed set-point [m/s]", ge=0.0, le=2.0)
    max_speed_mps: float = quantity(1.0, "Largest speed an operator may set [m/s]", ge=0.01, le=2.0)
    lookahead_m: float = quantity(0.75, "Pure-pursuit look-ahead distance L_d [m]", ge=0.1, le=10.0)
    alpha_filter_tau_s: float = quantity(
        0.25, "Time constant of the α command filter [s]", ge=0.0, le=5.0
    )
    speed_filter_tau_s: float = quantity(
        0.25, "Time constant of the speed command filter [s]", ge=0.0, le=5.0
    )
    goal_radius_m: float = quantity(
        0.25, "reached_goal: stopped within this of the last waypoint [m]", ge=0.01, le=10.0
    )
    timeout_s: float = quantity(
        0.0, "Mission time limit; 0: 60 s + 3 × path length / speed [s]", ge=0.0, le=86400.0
    )
    profile: ProfileTable = Field(default_factory=ProfileTable)
    gains: DriveGainsTable = Field(default_factory=DriveGainsTable)

    @model_validator(mode="after")
    def _speed_within_max(self) -> DriveTable:
        if self.speed_mps > self.max_speed_mps:
            raise ValueError(
                f"speed_mps: {self.speed_mps:g} m/s exceeds drive.max_speed_mps"
                f" ({self.max_speed_mps:g} m/s)"
            )
        return self


class TerrainTable(Section):
    """``[terrain]``: the terrain STL and the height grid."""

    file: str | None = Field(
        default=None, description="Terrain STL, relative to the scenario file (None: the Mars yard)"
    )
    grid_spacing_m: float = quantity(0.25, "Height-grid spacing [m]", ge=0.05, le=2.0)


class RoverTable(Section):
    """``[rover]``: rocker-bogie geometry and masses."""

    chassis_length_m: float = quantity(
        _ROVER.chassis_length_m, "Chassis length, 2 L [m]", ge=0.5, le=5.0
    )
    track_width_m: float = quantity(_ROVER.track_width_m, "Track width, 2 d [m]", ge=0.5, le=5.0)
    wheel_radius_m: float = quantity(_ROVER.wheel_radius_m, "Wheel radius R_w [m]", ge=0.05, le=1.0)
    wheel_width_m: float = quantity(_ROVER.wheel_width_m, "Wheel width [m]", ge=0.05, le=1.0)
    grousers_per_wheel: int = quantity(
        _ROVER.grousers_per_wheel, "Grousers on each wheel [1]", ge=6, le=72
    )
    grouser_radius_m: float = quantity(
        _ROVER.grouser_radius_m, "Grouser radius [m]", ge=0.002, le=0.05
    )
    chassis_mass_kg: float = quantity(
        _ROVER.chassis_mass_kg, "Chassis mass [kg]", ge=10.0, le=5000.0
    )
    axle_drop_m: float = quantity(
        _ROVER.axle_drop_m, "Chassis origin above the axles [m]", ge=0.1, le=2.0
    )
    bogie_pivot_drop_m: float = quantity(
        _ROVER.bogie_pivot_drop_m, "Bogie pivot below the rocker pivot [m]", ge=0.0, le=1.0
    )
    rocker_offset_y_m: float = quantity(
        _ROVER.rocker_offset_y_m, "Rocker sideways from the centre [m]", ge=0.1, le=2.5
    )
    steer_bracket_height_m: float = quantity(
        _ROVER.steer_bracket_height_m, "Steering bracket height [m]", ge=0.05, le=1.0
    )
    max_steer_deg: float = quantity(
        degree_default(_ROVER.max_steer_rad), "Steering limit ± [deg]", ge=5.0, le=85.0
    )
    rocker_mass_kg: float = quantity(_ROVER.rocker_mass_kg, "Rocker mass [kg]", ge=0.1, le=500.0)
    bogie_mass_kg: float = quantity(_ROVER.bogie_mass_kg, "Bogie mass [kg]", ge=0.1, le=500.0)
    bracket_mass_kg: float = quantity(
        _ROVER.bracket_mass_kg, "Steering bracket mass [kg]", ge=0.1, le=100.0
    )
    wheel_mass_kg: float = quantity(_ROVER.wheel_mass_kg, "Wheel mass [kg]", ge=0.1, le=200.0)
    differential_mass_kg: float = quantity(
        _ROVER.differential_mass_kg, "Differential bar mass [kg]", ge=0.1, le=100.0
    )
    rocker_pivot_x_m: float = quantity(
        _ROVER.rocker_pivot_x_m, "Rocker pivot forward of the centre [m]", ge=-2.0, le=2.0
    )


class DynamicsTable(Section):
    """``[dynamics]``: suspension and contacts (the drive and steering joints take their
    inertia, losses and torque limits from ``[motors]``)."""

    suspension_damping_nms: float = quantity(
        _DYNAMICS.suspension_damping_nms, "Rocker/bogie damping [N·m·s/rad]", ge=0.0, le=1e4
    )
    friction: float = quantity(
        _DYNAMICS.friction,
        "Sliding friction μ of every contact (the seed's dynamic range 0.6–0.65) [1]",
        ge=0.05,
        le=3.0,
    )
    contact_timeconst_s: float = quantity(
        _DYNAMICS.contact_timeconst_s,
        "Wheel–terrain contact time constant (≥ 8 physics steps resolves it) [s]",
        ge=0.001,
        le=1.0,
    )
    contact_dampratio: float = quantity(
        _DYNAMICS.contact_dampratio, "Contact damping ratio [1]", ge=0.1, le=10.0
    )
    gravity_mps2: float = quantity(_DYNAMICS.gravity_mps2, "Gravity [m/s²]", ge=0.0, le=30.0)


class PhysicsTable(Section):
    """``[physics]``: time steps."""

    timestep_s: float = quantity(_PHYSICS.timestep_s, "Physics step [s]", ge=1e-4, le=0.02)
    control_period_s: float = quantity(
        _PHYSICS.control_period_s,
        "Control period, a whole multiple of the step [s]",
        ge=1e-4,
        le=0.1,
    )
    impratio: float = quantity(
        _PHYSICS.impratio,
        "Frictional to normal constraint impedance of the elliptic friction cones [1]",
        ge=1.0,
        le=100.0,
    )
    settle_time_s: float = quantity(
        _PHYSICS.settle_time_s, "Settling before the mission clock starts [s]", ge=0.0, le=30.0
    )

    @model_validator(mode="after")
    def _whole_multiple(self) -> PhysicsTable:
        try:
            PhysicsConfig(  # noqa: B018 (its check)
                timestep_s=self.timestep_s, control_period_s=self.control_period_s
            ).substeps
        except ValueError as err:
            raise ValueError(f"control_period_s: {err}") from None
        return self


class SampleTable(Section):
    """``[sample]``: where the sample rests (the seed's site)."""

    x_m: float = quantity(72.3, "Sample x [m]", ge=-1e5, le=1e5)
    y_m: float = quantity(30.47, "Sample y [m]", ge=-1e5, le=1e5)


MISSION_KINDS = ("drive_and_pick", "drive")
"""``mission.kind``: drive the path then pick the sample, or drive it and end at the goal."""


class MissionTable(Section):
    """``[mission]``: what the mission does at the goal."""

    kind: str = Field(
        default="drive_and_pick",
        description="drive_and_pick: pick and store the sample at the goal; drive: the mission"
        " ends (and succeeds) at the goal",
    )

    @model_validator(mode="after")
    def _known_kind(self) -> MissionTable:
        if self.kind not in MISSION_KINDS:
            raise ValueError(f"kind: {self.kind[:40]!r} is not one of {', '.join(MISSION_KINDS)}")
        return self


class PathTable(Section):
    """``[path]``: the desired path."""

    file: str = Field(
        description="the desired path's file (CSV, JSON or .mat), relative to the scenario"
    )


class ScenarioFile(Section):
    """A whole scenario file."""

    name: str | None = Field(
        default=None, description="The scenario's name (None: the file's stem)"
    )
    description: str = Field(default="", description="One line for people")
    path: PathTable
    start: StartTable = Field(default_factory=StartTable)
    drive: DriveTable = Field(default_factory=DriveTable)
    terrain: TerrainTable = Field(default_factory=TerrainTable)
    rover: RoverTable = Field(default_factory=RoverTable)
    dynamics: DynamicsTable = Field(default_factory=DynamicsTable)
    physics: PhysicsTable = Field(default_factory=PhysicsTable)
    arm: ArmTable = Field(default_factory=ArmTable)
    sample: SampleTable = Field(default_factory=SampleTable)
    motors: MotorsTable = Field(default_factory=MotorsTable)
    mission: MissionTable = Field(default_factory=MissionTable)
    limits: LimitsTable = Field(default_factory=LimitsTable)
