"""``hexa bench bus``: the round trip of a 2-byte READ through hexa's bus against
DynamixelSDK and two reference masters, and the CPU use of an open bus."""

from __future__ import annotations

import asyncio
import functools
import time
from collections.abc import Awaitable, Callable
from typing import Any

from hexa.bench.bare import bare_async_reads, bare_reads
from hexa.bench.measure import Latencies
from hexa.bus import Bus
from hexa.bus.wait import WAIT_MODES, check_mode
from hexa.errors import BusTimeout, ConfigError, CorruptReply, TransportError
from hexa.protocol.control_table import AX12A
from hexa.protocol.packet import OVERHEAD
from hexa.runtime.realtime import run_realtime
from hexa.transports.registry import build_transport, create_transport

BITS_PER_BYTE = 10
PRESENT_POSITION = AX12A.PRESENT_POSITION.address


async def hexa_reads(port: str, servo_id: int, count: int, baudrate: int,
                     transport: str | None = None, wait: str = "sleep") -> Latencies:
    """``count`` 2-byte READs of Present Position through hexa's Bus on ``port`` (a transport
    spec), or on the device ``port`` through the ``transport`` named, awaiting each reply as
    ``wait`` says (:mod:`hexa.bus.wait`)."""
    out = Latencies()
    clock = time.perf_counter
    link = (create_transport(port, baudrate) if transport is None
            else build_transport(transport, port, baudrate))
    async with Bus(link, wait=wait) as bus:
        for _ in range(count):
            t0 = clock()
            try:
                await bus.read_bytes(servo_id, PRESENT_POSITION, 2)
            except TransportError:
                raise
            except Exception:
                out.failures += 1
                continue
            out.samples.append(clock() - t0)
    return out


def sdk_reads(port: str, servo_id: int, count: int, baudrate: int) -> Latencies:
    """The same READs with DynamixelSDK's ``read2ByteTxRx``. Raises :class:`ConfigError`
    when the SDK is not installed, :class:`TransportError` when it cannot open ``port``."""
    try:
        from dynamixel_sdk import COMM_SUCCESS, PacketHandler, PortHandler
    except ImportError:
        raise ConfigError(
            "hexa bench bus compares with DynamixelSDK: pip install 'hexa[bench]'"
        ) from None
    handler = PortHandler(port)
    if not handler.openPort() or not handler.setBaudRate(baudrate):
        raise TransportError("DynamixelSDK cannot open the port", port=port)
    packets = PacketHandler(1.0)
    out = Latencies()
    clock = time.perf_counter
    try:
        for _ in range(count):
            t0 = clock()
            _, result, _ = packets.read2ByteTxRx(handler, servo_id, PRESENT_POSITION)
            out.note(clock() - t0 if result == COMM_SUCCESS else None)
    finally:
        handler.closePort()
    return out


def bench_bus(
    port: str, *, count: int = 1000, servo_id: int = 1, baudrate: int = 1_000_000,
    rounds: int = 4, warmup: int = 20, transport: str = "serial-posix", wait: str = "sleep",
    cpu_s: float = 1.0,
) -> dict[str, Any]:
    """Median and p99 round trip of a 2-byte READ, hexa then SDK, alternating in ``rounds``
    blocks on the same port (so drift in the machine's load hits both). Two bare masters
    run in the same blocks for reference (``bare_*``: busy-polling, no framework;
    ``bare_async_*``: the least asyncio can do, see :mod:`hexa.bench.bare`): how close any
    master can come to the port's floor, and any master that sleeps in asyncio. hexa's
    READs run over ``transport``, and over pyserial-asyncio in the same blocks
    (``pyserial_asyncio_*``).

    hexa runs once per reply wait (``sleep``, ``spin``, ``hybrid``) in every block; ``wait``
    picks the one whose figures are ``hexa_*`` and ``ratio`` (and pyserial-asyncio's), and
    ``modes`` holds each one's, with the process's idle and busy CPU share with a bus open in
    that mode (:func:`bus_cpu`, ``cpu_s`` idle and half that busy)."""
    wait = check_mode(wait)
    kinds = {**{f"hexa_{mode}": Latencies() for mode in WAIT_MODES}, "sdk": Latencies(),
             "bare": Latencies(), "bare_async": Latencies(), "pyserial_asyncio": Latencies()}
    measures: dict[str, Callable[[str, int, int, int], Latencies]] = {
        **{f"hexa_{mode}": functools.partial(_hexa_block, transport=transport, wait=mode)
           for mode in WAIT_MODES},
        "sdk": sdk_reads, "bare": bare_reads, "bare_async": _bare_async_block,
        "pyserial_asyncio": functools.partial(_hexa_block, transport="pyserial-asyncio",
                                              wait=wait),
    }
    per_round = max(1, count // rounds)
    for _ in range(rounds):
        for name, mine in kinds.items():
            measures[name](port, servo_id, warmup, baudrate)
            block = measures[name](port, servo_id, per_round, baudrate)
            mine.samples += block.samples
            mine.failures += block.failures
    hexa, sdk = kinds[f"hexa_{wait}"], kinds["sdk"]
    figures: dict[str, Any] = {
        "port": port, "id": servo_id, "count": per_round * rounds, "baudrate": baudrate,
        "transport": transport, "bus_wait": wait,
        "hexa_median_us": hexa.median_us, "hexa_p99_us": hexa.p99_us,
        "hexa_failures": hexa.failures,
        "sdk_median_us": sdk.median_us, "sdk_p99_us": sdk.p99_us, "sdk_failures": sdk.failures,
        "ratio": hexa.median_us / sdk.median_us,
        "wire_floor_us": _read_floor_us(baudrate),
    }
    for name in ("bare", "bare_async", "pyserial_asyncio"):
        figures |= {f"{name}_median_us": kinds[name].median_us,
                    f"{name}_p99_us": kinds[name].p99_us,
                    f"{name}_failures": kinds[name].failures}
    figures["modes"] = {}
    for mode in WAIT_MODES:
        mine = kinds[f"hexa_{mode}"]
        cpu = run_realtime(bus_cpu(port, cpu_s, cpu_s / 2, servo_id, baudrate, wait=mode))
        figures["modes"][mode] = {
            "median_us": mine.median_us, "p99_us": mine.p99_us, "failures": mine.failures,
            "ratio": mine.median_us / sdk.median_us, "idle_cpu": cpu["idle_cpu"],
            "busy_cpu": cpu["busy_cpu"],
        }
    return figures


def _hexa_block(port: str, servo_id: int, count: int, baudrate: int,
                transport: str | None = None, wait: str = "sleep") -> Latencies:
    return run_realtime(hexa_reads(port, servo_id, count, baudrate, transport, wait))


def _bare_async_block(port: str, servo_id: int, count: int, baudrate: int) -> Latencies:
    return run_realtime(bare_async_reads(port, servo_id, count, baudrate))


def _read_floor_us(baudrate: int, return_delay_s: float = 0.0) -> float:
    """Wire time of a 2-byte READ: 8-byte request, return delay, 8-byte status."""
    return (2 * (OVERHEAD + 2) * BITS_PER_BYTE / baudrate + return_delay_s) * 1e6


async def bus_cpu(port: str, idle_s: float, busy_s: float, servo_id: int = 1,
                  baudrate: int = 1_000_000, wait: str = "sleep") -> dict[str, float]:
    """Fraction of one core this process uses with a bus open on ``port`` awaiting replies
    as ``wait`` says: idle (no transaction for ``idle_s``) and busy (READs back to back for
    ``busy_s``)."""
    async with Bus(create_transport(port, baudrate), wait=wait) as bus:
        await _first_ping(bus, servo_id)
        idle = await _cpu_share(lambda: asyncio.sleep(idle_s))

        failures = 0

        async def busy() -> None:
            nonlocal failures
            end = time.perf_counter() + busy_s
            while time.perf_counter() < end:
                try:
                    await bus.read_bytes(servo_id, PRESENT_POSITION, 2)
                except (BusTimeout, CorruptReply):
                    failures += 1  # a scheduling hiccup on a loaded machine: keep measuring

        busy_share = await _cpu_share(busy)
        reads = bus.stats.transactions
    return {"idle_cpu": idle, "busy_cpu": busy_share, "reads": float(reads),
            "failures": float(failures)}


async def _first_ping(bus: Bus, servo_id: int, attempts: int = 5) -> None:
    """Ping ``servo_id`` until it answers (a peer on a loaded machine may miss a few)."""
    for attempt in range(attempts):
        try:
            await bus.ping(servo_id)
            return
        except BusTimeout:
            if attempt == attempts - 1:
                raise


async def _cpu_share(work: Callable[[], Awaitable[None]]) -> float:
    wall0, cpu0 = time.perf_counter(), time.process_time()
    await work()
    return (time.process_time() - cpu0) / (time.perf_counter() - wall0)
