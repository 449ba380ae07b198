"""A gamepad through Linux evdev: left stick velocity, right stick turn, buttons for the rest.

Optional: needs the ``evdev`` package (``pip install 'hexa[gamepad]'``) and a readable
``/dev/input/event*`` device with two sticks. :class:`StickMapper` turns raw events into the
driver's inputs and knows nothing of evdev (its codes are the kernel's input-event codes), so
it is tested without a device.

| input | does |
| --- | --- |
| left stick up / down | forward / back |
| left stick left / right | sideways left / right |
| right stick left / right | turn left / right |
| A (south) | stop |
| right / left shoulder | body up / down |
| Start, Mode | stand down and exit |
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from hexa.teleop.drive import Driver

EV_KEY, EV_ABS = 0x01, 0x03
ABS_X, ABS_Y, ABS_RX = 0x00, 0x01, 0x03
BTN_SOUTH, BTN_TL, BTN_TR, BTN_START, BTN_MODE = 0x130, 0x136, 0x137, 0x13B, 0x13C
DEAD_ZONE = 0.1
"""Fraction of a stick's travel around its centre read as zero."""
BUTTONS = {BTN_SOUTH: " ", BTN_TR: "r", BTN_TL: "f", BTN_START: "esc", BTN_MODE: "esc"}
"""Button → the key it stands for (:data:`hexa.teleop.drive.KEYS`)."""


@dataclass
class StickMapper:
    """Raw stick and button events to the driver's inputs. ``ranges`` gives each axis code's
    (min, max) as the device reports it."""

    ranges: Mapping[int, tuple[int, int]]
    dead_zone: float = DEAD_ZONE
    axes: dict[int, float] = field(default_factory=dict)

    def axis(self, code: int, value: int) -> float:
        """The axis at ``value`` as −1..1 (minimum → −1), the dead zone taken out."""
        lo, hi = self.ranges.get(code, (-32768, 32767))
        centre, half = (lo + hi) / 2, max(1e-9, (hi - lo) / 2)
        u = max(-1.0, min(1.0, (value - centre) / half))
        if abs(u) <= self.dead_zone:
            return 0.0
        return (abs(u) - self.dead_zone) / (1 - self.dead_zone) * (1 if u > 0 else -1)

    def event(self, kind: int, code: int, value: int) -> tuple[float, float, float] | str | None:
        """One event: the sticks' (forward, left, turn_left) after a stick moved, the key a
        pressed button stands for, or None."""
        if kind == EV_KEY and value == 1:
            return BUTTONS.get(code)
        if kind != EV_ABS or code not in (ABS_X, ABS_Y, ABS_RX):
            return None
        self.axes[code] = self.axis(code, value)
        # stick up is the axis' minimum; stick left is the minimum too
        return (-self.axes.get(ABS_Y, 0.0), -self.axes.get(ABS_X, 0.0),
                -self.axes.get(ABS_RX, 0.0))


def find_gamepad() -> Any | None:
    """The first input device with both sticks and a south button, or None (also when evdev
    is not installed or no device is readable)."""
    try:
        import evdev
    except ImportError:
        return None
    for path in evdev.list_devices():
        try:
            device = evdev.InputDevice(path)
        except OSError:
            continue
        caps: dict[int, Any] = device.capabilities()  # EV_ABS: (code, AbsInfo) pairs
        axes = {code for code, _ in caps.get(EV_ABS, [])}
        if {ABS_X, ABS_Y, ABS_RX} <= axes and BTN_SOUTH in caps.get(EV_KEY, []):
            return device
        device.close()
    return None


async def drive_with(device: Any, driver: Driver) -> None:
    """Read ``device`` (an ``evdev.InputDevice``) until the driver quits, feeding the driver."""
    ranges = {code: (info.min, info.max) for code, info in device.capabilities().get(EV_ABS, [])}
    mapper = StickMapper(ranges)
    async for ev in device.async_read_loop():
        out = mapper.event(ev.type, ev.code, ev.value)
        if isinstance(out, tuple):
            driver.set_axes(*out)
        elif isinstance(out, str):
            driver.press(out)
        if driver.quit:
            return
