"""Heading and track hold: the trunk IMU closes the loop that position feedback leaves open.

Servo position feedback says where the feet are relative to the trunk, never how the trunk is
turned on the ground: a foot that slips a little at every step turns the robot without the
odometry noticing, and the walk drifts off its track (the open-loop yaw of the adaptive
tripod on the mock-up: about 6° a metre). :class:`HeadingHold` corrects it once per step,
before the step's footholds are planned:

- **heading**: the error is the IMU's yaw change since the walk started less the *commanded*
  heading change (the integral of the commanded turn, ``turn_deg_per_cycle`` per cycle, or a
  velocity command's yaw rate); the next step turns by the commanded turn minus
  ``yaw_gain`` × the error, the correction limited to ``max_turn_deg`` a step;
- **track**: the trunk's displacement at each step as the odometry has it (in the trunk's
  frame, which it knows) is turned by the IMU's heading, and its component across the commanded
  walking direction summed: the lateral offset from the commanded track. The next step walks
  ``atan(track_gain × offset / step length)`` off the commanded direction (at most
  ``max_side_deg``), back towards the track, while the trunk keeps its heading.

The hold reads the yaw of the run's IMU (``GaitContext.imu``, :mod:`hexa.imu`: the twin's trunk
IMU, or the one ``imu.name`` configures on a robot). Without one, or on legs without a yaw joint
(which cannot turn or side-step), the heading is open loop and :meth:`HeadingHold.begin` says so
once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from hexa.log import get_logger

if TYPE_CHECKING:
    from hexa.config.models import HeadingHoldConfig
    from hexa.gaits.context import GaitContext

log = get_logger(__name__)


@dataclass(frozen=True, slots=True)
class StepCorrection:
    """What the hold adds to the next step's command."""

    turn_rad: float = 0.0
    """Extra yaw of this step's body shift [rad] (positive left)."""
    side_rad: float = 0.0
    """Offset of this step's walking direction from the commanded one [rad] (positive left)."""


NONE = StepCorrection()


@dataclass(slots=True)
class _Track:
    imu_yaw0: float
    imu_yaw: float
    odo_yaw0: float
    x: float
    y: float
    odo_yaw: float
    commanded: float = 0.0
    """Commanded heading change since the walk started [rad]."""
    lateral: float = 0.0
    error: float = 0.0
    errors: list[float] = field(default_factory=list)
    """The heading errors measured at the last steps (at most a gait cycle's)."""
    laterals: list[float] = field(default_factory=list)
    """The lateral offsets estimated at the last steps (at most a gait cycle's)."""


class HeadingHold:
    """Holds the commanded heading and track, one correction per step (module docstring)."""

    def __init__(self, config: HeadingHoldConfig) -> None:
        self.config = config
        self.max_turn = math.radians(config.max_turn_deg)
        self.max_side = math.radians(config.max_side_deg)
        self._track: _Track | None = None
        self.correction = NONE
        self.open_loop = True

    @property
    def yaw_error(self) -> float | None:
        """The last measured heading error (IMU less commanded) [rad], None before the first."""
        t = self._track
        return None if t is None else t.error

    @property
    def lateral(self) -> float | None:
        """The last estimated offset from the commanded track [m] (left positive)."""
        return None if self._track is None else self._track.lateral

    def begin(self, ctx: GaitContext) -> None:
        """Start holding the present heading and track (a walk starts)."""
        self._track = None
        self.correction = NONE
        sensor = ctx.imu
        self.open_loop = not self.config.enabled or sensor is None
        if not self.config.enabled:
            return
        if sensor is None:
            log.warning("heading_open_loop", reason="no IMU configured",
                        detail="heading and track are not held")
            return
        planar = [leg.name for leg in ctx.robot.legs if leg.coxa is None]
        if planar:
            self.open_loop = True
            log.warning("heading_open_loop", reason="legs without a yaw joint cannot turn",
                        legs=planar)
            return
        yaw = sensor.yaw()
        if yaw is None:
            self.open_loop = True
            log.warning("heading_open_loop", reason="the IMU gives no yaw")
            return
        body = ctx.odometry.body
        self._track = _Track(yaw, yaw, body.yaw, body.x, body.y, body.yaw)

    def correct(
        self, ctx: GaitContext, *, turn_rad: float, direction_rad: float, step_m: float,
        cycle_steps: int = 1,
    ) -> StepCorrection:
        """The correction of the next step, whose command is a turn of ``turn_rad``, walking
        ``direction_rad`` off the trunk's heading, ``step_m`` of trunk travel, in a gait
        cycle of ``cycle_steps`` steps. Measures the heading and the step just walked, then
        advances the commanded heading by the turn.

        In a cycle of more than two steps the correction acts on the errors averaged over the
        last cycle: within it the trunk yaws and sways with the gait itself (a crawl's trunk
        stands over the centroid of other feet after each of its four steps, up to a few
        degrees and a centimetre apart), and a hold correcting each step's sample steers
        against that periodic motion, not the drift. The gain is then shared out over the
        cycle (``yaw_gain`` and ``track_gain`` × 2 / ``cycle_steps``), which keeps the
        averaged loop about as damped as the per-step one. A two-step cycle (the tripod's two
        mirror-image steps) is corrected step by step."""
        t = self._track
        sensor = ctx.imu
        yaw = None if sensor is None or t is None else sensor.yaw()
        if t is None or yaw is None:
            self.correction = NONE
            return NONE
        yaw = t.imu_yaw + math.remainder(yaw - t.imu_yaw, math.tau)  # unwrapped
        body = ctx.odometry.body
        dx, dy = body.x - t.x, body.y - t.y
        # the odometry's displacement, turned from its heading to the IMU's (both mid-step)
        skew = ((t.imu_yaw + yaw) / 2 - t.imu_yaw0) - ((t.odo_yaw + body.yaw) / 2 - t.odo_yaw0)
        c, s = math.cos(skew), math.sin(skew)
        ex, ey = c * dx - s * dy, s * dx + c * dy
        walking = t.odo_yaw0 + t.commanded + direction_rad
        t.lateral += -math.sin(walking) * ex + math.cos(walking) * ey
        t.imu_yaw, t.x, t.y, t.odo_yaw = yaw, body.x, body.y, body.yaw
        cfg = self.config
        t.error = (yaw - t.imu_yaw0) - t.commanded
        window = cycle_steps if cycle_steps > 2 else 1
        error = _average(t.errors, t.error, window)
        lateral = _average(t.laterals, t.lateral, window)
        share = min(1.0, 2.0 / window)
        turn = _clamp(-cfg.yaw_gain * share * error, self.max_turn)
        side = 0.0
        if step_m > 0:
            side = _clamp(math.atan(-cfg.track_gain * share * lateral / step_m), self.max_side)
        t.commanded += turn_rad
        self.correction = StepCorrection(turn, side)
        return self.correction


def _average(samples: list[float], value: float, window: int) -> float:
    """Append ``value`` to ``samples``, keep the last ``window``, return their mean."""
    samples.append(value)
    del samples[:-window]
    return sum(samples) / len(samples)


def _clamp(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))
