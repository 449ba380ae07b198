"""Recording a run: set points, readings, events, trunk pose, IMU and bus statistics.

A :class:`Recording` hangs a listener on the control loop: after every tick it writes what the
tick wrote and read, the events published since the last tick, the trunk pose (the twin's truth,
else the odometry estimate), the IMU samples the twin took meanwhile and, at
``telemetry.bus_stats_rate_hz``, the bus counters — to every sink in ``plugins.sinks`` (the
built-in ``mcap`` by default), which thins channels to the configured rates and flushes as it
goes, so a crash loses little.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from hexa.events import Event, Subscription
from hexa.telemetry.recorder import Sink, SinkGroup

if TYPE_CHECKING:
    from hexa.runtime.control_loop import Tick
    from hexa.runtime.robot import Robot


class Recording:
    """Writes a running robot's data to ``sink`` after every control tick."""

    def __init__(self, robot: Robot, sink: Sink) -> None:
        self.robot = robot
        self.sink = sink
        self._events: Subscription[Event] = robot.events.subscribe(maxsize=100_000)
        self._bus_period = 1.0 / robot.config.telemetry.bus_stats_rate_hz
        self._next_bus = 0.0
        self._write_twin = getattr(sink, "write_twin_state", None)
        """The sink's optional twin-state writer (``/twin/qpos``, for ``hexa render``)."""
        self._remove = robot.loop.add_listener(self.on_tick)
        self.closed = False

    @classmethod
    def open(cls, robot: Robot, path: str | Path) -> Recording:
        """Build the configured sinks at ``path`` and start recording ``robot``'s loop."""
        tel = robot.config.telemetry
        options: dict[str, Any] = {
            "rates": {"servo": tel.servo_rate_hz, "pose": tel.pose_rate_hz,
                      "imu": tel.imu_rate_hz, "bus": tel.bus_stats_rate_hz},
            "chunk_size": tel.chunk_size_kib * 1024,
        }
        sinks = [
            robot.plugins.create("sink", name, path=path, robot=robot.config.robot, **options)
            for name in robot.config.plugins.sinks
        ]
        sink: Sink = sinks[0] if len(sinks) == 1 else SinkGroup(sinks)
        sink.write_metadata("config", {"json": robot.config.model_dump_json()})
        return cls(robot, sink)

    def on_tick(self, tick: Tick) -> None:
        sink, t = self.sink, tick.time
        joints = self.robot.joints
        for sid, sp in tick.written.items():
            sink.write_servo(t, sid, set_point=sp, position=tick.positions.get(sid))
        for sid, pos in tick.positions.items():
            if sid not in tick.written:
                sink.write_servo(t, sid, set_point=joints.set_point(sid), position=pos)
        for event in self._events.drain():
            sink.write_event(event)
        backend = self.robot.backend
        pose = backend.trunk_pose() or self.robot.odometry.body
        sink.write_pose(t, pose.as_tuple())
        if backend.twin is not None and self._write_twin is not None:
            self._write_twin(t, backend.twin.world.data.qpos)
        imu = backend.drain_imu()
        if imu is not None:
            offset = backend.t0
            for i in range(len(imu)):
                sink.write_imu(
                    float(imu.t[i]) + offset, imu.acc[i].tolist(), imu.gyro[i].tolist(),
                    imu.quat[i].tolist(),
                )
        if t >= self._next_bus:
            self._next_bus = t + self._bus_period
            sink.write_bus_stats(t, self.robot.bus.stats.as_dict())

    def close(self) -> None:
        """Write what is left and close the sinks (idempotent)."""
        if self.closed:
            return
        self.closed = True
        self._remove()
        for event in self._events.drain():
            self.sink.write_event(event)
        self._events.close()
        self.sink.close()
