"""An emulated AX-12A femur on its own bench: the rig the detector tests swing down.

One `EmulatedServo` on a `DynamicShaft` (the twin's servo law, 0.5 ms steps), with an optional
obstacle: a stiff spring that pushes back once the shaft passes `CONTACT_TICK` going down.
"""

from __future__ import annotations

from hexa.config.sim import ServoModelConfig
from hexa.emulator.dynamics import DynamicShaft
from hexa.emulator.servo import EmulatedServo

CONTACT_TICK = 500
"""Where the obstacle's spring starts, in position ticks."""
SHAFT_DT_S = 0.0005
SPRING_PER_TICK = 0.5
"""The obstacle's stiffness: external torque per tick of depth past `CONTACT_TICK`."""


class FemurRig:
    """The femur starting at tick 700, torque on.

    ``whole_steps``: `advance` integrates only whole shaft steps (up to the last one not past
    ``t``), as a servo sampled on its own clock; otherwise it ends exactly at ``t``.
    """

    def __init__(self, servo_id: int, obstacle: bool, *, whole_steps: bool = False) -> None:
        self.servo = EmulatedServo(servo_id, position=700)
        self.servo.set("TORQUE_ENABLE", 1)
        self.shaft = DynamicShaft([self.servo], ServoModelConfig(), dt=SHAFT_DT_S)
        self.obstacle = obstacle
        self.whole_steps = whole_steps

    def advance(self, t: float) -> None:
        """Integrate up to ``t``, the spring's force each step."""
        while True:
            if self.whole_steps:
                if self.shaft.time + SHAFT_DT_S > t + 1e-9:
                    return
                end = self.shaft.time + SHAFT_DT_S
            else:
                if self.shaft.time >= t - 1e-9:
                    return
                end = min(t, self.shaft.time + SHAFT_DT_S)
            self.shaft.refresh(end)
            depth = CONTACT_TICK - self.shaft.position[0]
            self.shaft.external_torque[0] = (
                SPRING_PER_TICK * depth if self.obstacle and depth > 0 else 0.0
            )

    def write(self, goal: int, t: float) -> None:
        """A Goal Position write landing at ``t``."""
        self.advance(t)
        self.servo.set("GOAL_POSITION", goal)
        self.shaft.on_write(self.servo, 30, 2, t)

    def read(self, t: float) -> int:
        """Present Position sampled at ``t``."""
        self.advance(t)
        return round(float(self.shaft.position[0]))
