"""The host process of a run on a serial port, set up for real time (the ``realtime`` config
section): SCHED_FIFO at a priority, a set of processors, locked memory, the processors' wake-up
latency held short.

Each part is asked of the kernel and, where it is refused (no CAP_SYS_NICE or rtprio limit, a
processor that is not there, no CAP_IPC_LOCK), logged as ``realtime_refused`` with the reason;
the run goes on as it is. :func:`apply` says what took; :func:`release` gives up what is held
for the run's length (the latency request). Threads started later (the telemetry writer)
inherit the scheduling of the thread that starts them.

The wake-up latency is the kernel's PM QoS request (``/dev/cpu_dma_latency``, what cyclictest
asks for): while the file is held open with a value, an idle processor stays in an idle state
it leaves within that many µs; at 0 it polls instead of halting. On a virtual machine a halted
processor is woken by the hypervisor, which on a small shared host took 0.5–5 ms in about 2 % of
a pty's hand-overs (docs/performance.md); the cost is idle processors kept busy for the run.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import struct
import sys

from hexa import log
from hexa.config.models import RealtimeConfig

_log = log.get_logger(__name__)

MCL_CURRENT, MCL_FUTURE = 1, 2
"""mlockall(2) flags (Linux)."""
CPU_LATENCY_DEVICE = "/dev/cpu_dma_latency"
"""The PM QoS device a processor wake-up latency is asked of (Linux)."""

_held: list[int] = []
"""File descriptors held open for the run (the latency request)."""


def apply(setup: RealtimeConfig) -> list[str]:
    """Set up the calling process as ``setup`` says; what took (``"SCHED_FIFO 50"``,
    ``"cpus 1"``, ``"memory locked"``), each refusal logged."""
    took: list[str] = []
    if setup.priority:
        reason = _fifo(setup.priority)
        if reason is None:
            took.append(f"SCHED_FIFO {setup.priority}")
        else:
            _log.warning("realtime_refused", part="priority", priority=setup.priority,
                         reason=reason)
    if setup.cpus:
        try:
            os.sched_setaffinity(0, setup.cpus)
            took.append("cpus " + ",".join(map(str, setup.cpus)))
        except (OSError, AttributeError, ValueError) as exc:
            _log.warning("realtime_refused", part="cpus", cpus=setup.cpus, reason=str(exc))
    if setup.lock_memory:
        reason = _lock_memory()
        if reason is None:
            took.append("memory locked")
        else:
            _log.warning("realtime_refused", part="lock_memory", reason=reason)
    if setup.cpu_latency_us is not None:
        reason = _hold_cpu_latency(setup.cpu_latency_us)
        if reason is None:
            took.append(f"cpu latency {setup.cpu_latency_us} us")
        else:
            _log.warning("realtime_refused", part="cpu_latency_us",
                         cpu_latency_us=setup.cpu_latency_us, reason=reason)
    if took:
        _log.info("realtime_setup", took=took)
    return took


def release() -> None:
    """Give up what :func:`apply` holds for the run (the latency request); idempotent."""
    while _held:
        with contextlib.suppress(OSError):
            os.close(_held.pop())


def _hold_cpu_latency(microseconds: int) -> str | None:
    """Hold a PM QoS request for at most ``microseconds`` of processor wake-up latency until
    :func:`release`; why not, or ``None``."""
    try:
        fd = os.open(CPU_LATENCY_DEVICE, os.O_WRONLY)
    except OSError as exc:
        return f"{CPU_LATENCY_DEVICE}: {exc.strerror or exc}"
    try:
        os.write(fd, struct.pack("i", microseconds))
    except OSError as exc:
        os.close(fd)
        return f"{CPU_LATENCY_DEVICE}: {exc.strerror or exc}"
    release()  # one request at a time: the newest
    _held.append(fd)
    return None


def _fifo(priority: int) -> str | None:
    """Put the calling thread under SCHED_FIFO at ``priority``; why not, or ``None``."""
    policy = getattr(os, "SCHED_FIFO", None)
    if policy is None:
        return "SCHED_FIFO is not available on this platform"
    try:
        os.sched_setscheduler(0, policy, os.sched_param(priority))
    except OSError as exc:
        return exc.strerror or str(exc)
    return None


def _lock_memory() -> str | None:
    """mlockall(MCL_CURRENT | MCL_FUTURE); why not, or ``None``."""
    if not sys.platform.startswith("linux"):
        return "mlockall is Linux only here"
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL(None, use_errno=True)
        if int(libc.mlockall(MCL_CURRENT | MCL_FUTURE)) == 0:
            return None
        return os.strerror(ctypes.get_errno())
    return "no libc mlockall"
