"""Settings of the simulated robot (the MuJoCo twin): terrain, seed, time steps, servo model.

Every field has a default, so ``SimConfig()`` is the twin on flat ground. The servo motor
figures are the AX-12A datasheet's; friction, rotor inertia and thermal figures are estimates
(see docs/simulation.md).
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

_STEP_TOLERANCE = 1e-9


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class TerrainConfig(_Model):
    """Which terrain plugin builds the ground, and its parameters (passed as keywords)."""

    name: str = Field("flat", description="entry point name in group hexa.terrains")
    params: dict[str, Any] = Field(default_factory=dict, description="keyword arguments")


class ServoModelConfig(_Model):
    """AX-12A motor, gearbox and thermal parameters used by the twin and DynamicShaft."""

    supply_voltage: float = Field(11.1, gt=0, le=14, description="servo supply [V]")
    stall_torque: float = Field(1.5, gt=0, description="output stall torque at 12 V [N·m]")
    stall_current: float = Field(1.5, gt=0, description="stall current at 12 V [A]")
    no_load_rpm: float = Field(59.0, gt=0, description="output no-load speed at 12 V [rpm]")
    gear_ratio: float = Field(254.0, gt=0, description="gearbox reduction")
    rotor_inertia: float = Field(4.6e-8, ge=0, description="motor rotor inertia [kg·m²]")
    coulomb_friction: float = Field(0.03, ge=0, description="gearbox dry friction [N·m]")
    viscous_friction: float = Field(0.01, ge=0, description="gearbox viscous [N·m·s/rad]")
    ambient_temperature: float = Field(25.0, description="[°C]")
    thermal_resistance: float = Field(8.0, gt=0, description="winding to ambient [K/W]")
    thermal_capacity: float = Field(10.0, gt=0, description="winding and case [J/K]")
    nominal_load_inertia: float = Field(
        1e-3, ge=0, description="link inertia DynamicShaft drives in the standalone emulator"
    )

    @property
    def armature(self) -> float:
        """Rotor inertia reflected to the output shaft [kg·m²]."""
        return self.rotor_inertia * self.gear_ratio**2

    @property
    def no_load_speed(self) -> float:
        """Output no-load speed at 12 V [rad/s]."""
        return self.no_load_rpm * math.tau / 60.0

    @property
    def back_emf_damping(self) -> float:
        """The motor line's slope, stall / ω₀ [N·m·s/rad]: a viscous damping when driven."""
        return self.stall_torque / self.no_load_speed

    @property
    def drive_torque(self) -> float:
        """Output torque at full duty and standstill at the supply voltage [N·m]."""
        return self.stall_torque * self.supply_voltage / 12.0


class ContactConfig(_Model):
    """How MuJoCo solves the robot's contacts with the ground: its friction cone and solver."""

    cone: Literal["pyramidal", "elliptic"] = Field(
        "pyramidal", description="friction cone: MuJoCo's four-sided pyramid, or Coulomb's"
    )
    impratio: float = Field(
        1.0, ge=1, le=1000,
        description="friction over normal impedance; > 1: less creep below the friction limit",
    )
    noslip_iterations: int = Field(
        0, ge=0, le=100, description="passes of MuJoCo's no-slip post-solver (0: none)"
    )


class SimConfig(_Model):
    """The sim backend: what the twin simulates and how finely."""

    terrain: TerrainConfig = TerrainConfig()
    seed: int = Field(0, ge=0, description="seeds the terrain generator (and any noise)")
    physics_dt: float = Field(0.0025, gt=0, le=0.005, description="MuJoCo time step [s]")
    imu_rate_hz: float = Field(400.0, gt=0, le=2000, description="IMU sampling rate [Hz]")
    imu_buffer: int = Field(8192, ge=16, description="IMU samples kept until drained")
    settle_s: float = Field(0.3, ge=0, le=10, description="settling time in stance at start")
    realtime_idle_s: float = Field(
        0.005, gt=0, le=1, description="hexa emulate --world: step the world this often idle"
    )
    servo: ServoModelConfig = ServoModelConfig()
    contact: ContactConfig = ContactConfig()

    @model_validator(mode="after")
    def _divides(self) -> SimConfig:
        period = 1.0 / self.imu_rate_hz
        ratio = period / self.physics_dt
        if abs(ratio - round(ratio)) > _STEP_TOLERANCE * max(1.0, ratio) or round(ratio) < 1:
            raise ValueError(
                f"physics_dt {self.physics_dt} s must divide the IMU period {period} s "
                f"(imu_rate_hz {self.imu_rate_hz})"
            )
        return self

    @property
    def imu_decimation(self) -> int:
        """Physics steps per IMU sample."""
        return round(1.0 / (self.imu_rate_hz * self.physics_dt))
