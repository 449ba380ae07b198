"""Transports found by name in the ``hexa.transports`` entry-point group, loaded lazily.

A transport spec is ``NAME:PORT`` (``loopback:1-18``, ``serial:/dev/ttyUSB0``), a bare
transport name (``loopback``), or a device path or pyserial URL (``/dev/ttyUSB0``, ``COM3``,
``socket://host:port``), which means ``serial``. A factory is imported only
when chosen, so a plugin whose dependencies are missing fails only when used.
"""

from __future__ import annotations

from importlib.metadata import EntryPoint, entry_points
from typing import Any

from hexa.errors import PluginError
from hexa.transports.base import Transport, TransportFactory

GROUP = "hexa.transports"
DEFAULT_TRANSPORT = "serial"

_loaded: dict[str, TransportFactory] = {}


def _entry_points() -> dict[str, EntryPoint]:
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def available_transports() -> list[str]:
    """Names of every installed transport, sorted."""
    return sorted(_entry_points())


def get_transport_factory(name: str) -> TransportFactory:
    """The factory registered as ``name``.

    Raises :class:`PluginError` listing the available names when ``name`` is unknown, or
    naming the plugin when it fails to import.
    """
    if name in _loaded:
        return _loaded[name]
    points = _entry_points()
    if name not in points:
        known = ", ".join(sorted(points)) or "none installed"
        raise PluginError(f"unknown transport {name!r}; available: {known}")
    try:
        factory = points[name].load()
    except Exception as exc:
        raise PluginError(f"transport {name!r} failed to load: {exc}") from exc
    if not callable(factory):
        raise PluginError(f"transport {name!r} ({points[name].value}) is not callable")
    _loaded[name] = factory
    return factory  # type: ignore[no-any-return]


def split_spec(spec: str) -> tuple[str, str]:
    """``(transport name, port)`` of a transport spec (see the module docstring)."""
    name, sep, _rest = spec.partition(":")
    if not sep:
        return (spec, spec) if spec in _entry_points() else (DEFAULT_TRANSPORT, spec)
    if "://" in spec or spec.startswith(("/", ".", "\\")) or len(name) == 1:
        return DEFAULT_TRANSPORT, spec  # a path, C:\…, or a pyserial URL (socket://…)
    if name == DEFAULT_TRANSPORT:
        return name, _rest
    return name, spec


def create_transport(spec: str, baudrate: int = 1_000_000, **options: Any) -> Transport:
    """A (not yet opened) transport for ``spec``.

    The factory receives the port string: the path for ``serial`` (``serial:`` stripped),
    the whole spec for the others (``loopback:1-18``), which parse their own form.
    """
    name, port = split_spec(spec)
    return get_transport_factory(name)(port, baudrate, **options)


async def open_transport(spec: str, baudrate: int = 1_000_000, **options: Any) -> Transport:
    """Create the transport for ``spec`` and open it (raises :class:`TransportError`)."""
    transport = create_transport(spec, baudrate, **options)
    await transport.open()
    return transport
