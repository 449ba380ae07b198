"""The twin publishes one servo's present registers exactly as the full publish would."""

from __future__ import annotations

from hexa.config.models import HexaConfig
from hexa.sim.twin import Twin

PRESENT = slice(36, 47)  # Present Position .. Moving


def test_one_servo_refresh_writes_the_rows_a_full_publish_writes() -> None:
    cfg = HexaConfig()
    twin = Twin(cfg.robot, cfg.backend.sim)
    shaft, world = twin.shaft, twin.world
    for k, servo in enumerate(twin.servos):  # set every servo moving toward a new goal
        servo.set("GOAL_POSITION", servo.get("GOAL_POSITION") + (25 if k % 2 else -25))
        shaft.on_write(servo, 30, 2, 0.0)
    t = 0.0
    for _ in range(12):
        t += 0.004
        for servo in twin.servos[::5]:
            shaft.refresh_servo(servo, t)
        lazy = {s.id: bytes(s.memory[PRESENT]) for s in twin.servos[::5]}
        shaft.publish()
        full = {s.id: bytes(s.memory[PRESENT]) for s in twin.servos[::5]}
        assert lazy == full
        assert world.steps > 0
    moving = [s.get("MOVING") for s in twin.servos]
    assert any(moving)  # the comparison covered servos in motion, with nonzero speed words
