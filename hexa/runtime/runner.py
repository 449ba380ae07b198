"""Running a program on a robot with the right event loop, and the ``hexa run`` session.

:func:`run` builds the robot from a config and runs ``main(robot)`` on a virtual-time loop for
the twin, on :func:`hexa.runtime.realtime.realtime_loop` for a serial port (microsecond
timers; the default epoll loop rounds sub-ms waits up to 1 ms). :func:`session` is what ``hexa run``
does: stand up, walk to the run's limit (or a stop request, a fault, a fall), stand down,
torque off, and summarise.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Awaitable, Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from hexa import clock
from hexa.errors import HexaError
from hexa.events import RunStarted, RunStopped
from hexa.runtime import host_setup
from hexa.runtime.period import PeriodWatch
from hexa.runtime.realtime import run_realtime
from hexa.runtime.robot import Robot, WalkLimits
from hexa.runtime.safety import safe_stop, walk_safely
from hexa.runtime.summary import RunSummary, mark, summarize
from hexa.sim.virtual_time import run_virtual

if TYPE_CHECKING:
    from hexa.config.models import HexaConfig

T = TypeVar("T")


def run(
    main: Callable[[Robot], Awaitable[T]],
    config: str | Path | HexaConfig,
    *,
    port: str | None = None,
    overrides: Mapping[str, Any] | None = None,
    telemetry: str | Path | None = None,
    realtime: bool = False,
) -> T:
    """Assemble the robot ``config`` describes, run ``main(robot)`` inside ``async with robot``
    on the loop the backend needs (virtual time for the twin), and return its result.

    ``realtime`` paces the twin's virtual time to the wall clock (for a person steering it:
    :mod:`hexa.sim.paced`); a serial port runs in real time anyway, its process set up as the
    config's ``realtime`` section says (:mod:`hexa.runtime.host_setup`)."""
    robot = Robot.from_config(config, port=port, overrides=overrides, telemetry=telemetry)

    async def enter() -> T:
        async with robot:
            return await main(robot)

    if robot.virtual and realtime:
        from hexa.sim.paced import run_paced

        return run_paced(enter())
    if robot.virtual:
        return run_virtual(enter())
    host_setup.apply(robot.config.realtime)
    try:
        return run_realtime(enter())
    finally:
        host_setup.release()


run_on_twin = run
"""The same as :func:`run` (the twin is the default backend)."""


async def session(
    robot: Robot,
    limits: WalkLimits | None = None,
    *,
    on_started: Callable[[Robot], None] | None = None,
) -> RunSummary:
    """Stand up, walk until ``limits`` (default: the config's ``run`` section), a stop request
    (:meth:`Robot.request_stop`), a fault or a fall; then stand down, torque off, summarise.

    A :class:`HexaError` while walking (SafeStop, an unreachable foothold) ends the walk with
    reason ``fault``; the robot is still stood down if the bus allows. Cancellation (a second
    Ctrl-C) propagates after a best-effort torque off.
    """
    run_cfg = robot.config.run
    limits = limits or WalkLimits(run_cfg.duration_s, run_cfg.distance_m, run_cfg.gait_cycles)
    started_at, wall_start = clock.now(), clock.wall()
    reason, message = "done", ""
    await robot.stand_up()
    start = mark(robot)
    watch = PeriodWatch(robot.loop)
    watch.attach()  # warns early in the walk when t_con is not held
    robot.context.publish(RunStarted(time=clock.now(), gait=robot.gait.name))
    robot.plugins.hook.hexa_run_started(config=robot.config, robot=robot)
    if on_started is not None:
        on_started(robot)
    loop_dead = False
    try:
        await walk_safely(
            robot, duration_s=limits.duration_s, distance_m=limits.distance_m,
            gait_cycles=limits.gait_cycles,
        )
        if robot.stop_requested:
            reason = "interrupted"
    except HexaError as exc:
        reason, message = "fault", str(exc)
        if robot.loop.failure() is not None or getattr(exc, "servo_id", None) is not None:
            # a persistent servo fault: the control loop is gone or must not be trusted;
            # hold, lower the trunk and cut torque directly on the bus
            loop_dead = True
            message = (await safe_stop(robot, exc)).message
    except asyncio.CancelledError:
        with contextlib.suppress(Exception):
            await asyncio.shield(robot.torque_off())
        raise
    end = mark(robot)
    watch.detach()
    fell = robot.fell()  # now, not after standing down: sitting on blocks is no fall
    if reason == "done" and fell:
        reason, message = "fell", robot.fall_message
    robot.context.publish(RunStopped(time=clock.now(), reason=reason, message=message))
    if not loop_dead:
        try:
            await robot.stand_down()
            await robot.torque_off()
        except HexaError as exc:
            if reason != "fault":
                reason, message = "fault", str(exc)
    summary = summarize(robot, start, end, reason=reason, message=message,
                        started_at=started_at, wall_start=wall_start, fell=fell)
    robot.plugins.hook.hexa_run_finished(summary=summary.as_dict())
    return summary
