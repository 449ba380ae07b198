"""The twin's compiled physics loop, when it was built: :class:`World` steps through it.

:mod:`hexa.sim._stepper` (C, built with the package where a compiler is present) does what
:meth:`hexa.sim.world.World.step` does — ticks from the joint angles, the AX-12A law, drive
torques, ``mj_step``, the IMU ring — for many steps in one call, with the same arithmetic in the
same order, so the recorded data are the same to the bit. It calls ``mj_step`` at its address in
the mujoco package's own ``libmujoco``. Set ``HEXA_PURE_PYTHON=1`` (or pass ``compiled=False``
to :class:`World`) to step in Python; without the extension that is what happens anyway.
"""

from __future__ import annotations

import ctypes
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import mujoco
import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from hexa.servo.ax12 import AX12Bank
    from hexa.sim.imu import ImuBuffer

PURE_PYTHON_ENV = "HEXA_PURE_PYTHON"
F64 = NDArray[np.float64]
StepArrays = tuple[F64, F64, F64, F64, F64]


class CompiledStepper(Protocol):
    def run(self, n: int, k: int, profiled: bool, any_wheel: bool, /) -> int: ...


def _load() -> Callable[..., CompiledStepper] | None:
    try:
        from hexa.sim import _stepper  # type: ignore[attr-defined]
    except ImportError:
        return None
    factory: Callable[..., CompiledStepper] = _stepper.Stepper
    return factory


_FACTORY = _load()
_MJ_STEP: int | None = None


def _mj_step_address() -> int | None:
    """``mj_step``'s address in the libmujoco the mujoco package loaded (``None``: not found)."""
    global _MJ_STEP
    if _MJ_STEP is None:
        folder = Path(mujoco.__file__).parent
        for path in sorted(folder.glob("libmujoco.so*")) + sorted(folder.glob("libmujoco*.dylib")):
            try:
                address = ctypes.cast(ctypes.CDLL(str(path)).mj_step, ctypes.c_void_p).value
            except (OSError, AttributeError):
                continue
            if address:
                _MJ_STEP = address
                break
    return _MJ_STEP


def available() -> bool:
    """The compiled stepper is built, found ``mj_step`` and is not switched off."""
    if _FACTORY is None or os.environ.get(PURE_PYTHON_ENV, "") not in ("", "0"):
        return False
    return _mj_step_address() is not None


def compiled_stepper(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    *,
    dt: float,
    decimation: int,
    heat_every: int,
    joints: StepArrays,
    imu_block: F64 | None,
    bank: AX12Bank,
    imu: ImuBuffer,
) -> CompiledStepper | None:
    """A stepper over these arrays, or ``None`` where :func:`available` is false or the IMU
    sensors are not one block (then the world steps in Python). ``joints`` are the world's
    joint-angle view of ``qpos``, tick scale and zero, scratch positions and torque gain."""
    address = _mj_step_address() if available() else None
    if address is None or imu_block is None or _FACTORY is None:
        return None
    q, scale, zero, pos, gain = joints
    arrays = (
        q, scale, zero, pos, gain, data.ctrl,
        bank.goal, bank.setpoint, bank._step_lo, bank._step_hi, bank._idle,
        bank.margin_cw, bank.margin_ccw, bank._gain_cw, bank._gain_ccw,
        bank.punch, bank.limit, bank.wheel, bank.wheel_duty, bank._driven, bank.duty,
        imu_block, imu._rows, imu._state,
    )
    return _FACTORY(address, model._address, data._address, dt, decimation, heat_every, arrays)
