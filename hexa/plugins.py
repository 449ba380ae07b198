"""The plugin manager: finds plugins through entry points, blocks by name, builds registries.

Built-in plugins (package ``hexa_plugins``) are found exactly like a third party's: through the
``hexa`` entry-point group of the installed distribution. The core never imports them by name.

Blocking: ``block`` holds entry-point names (drop that whole plugin, e.g. ``builtin_sinks``) or
``role:name`` (drop one offering, e.g. ``gait:tripod``).
"""

from __future__ import annotations

import importlib.metadata as md
import inspect
import os
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import pluggy

from hexa import hookspecs
from hexa.errors import PluginError
from hexa.hookspecs import PROJECT, ROLE_HOOKS, Factory, Role

ROLES: tuple[Role, ...] = tuple(ROLE_HOOKS)
LOCAL_DIST = "<local>"


@dataclass(frozen=True, slots=True)
class PluginEntry:
    """One offering in a role: its factory and the distribution (and plugin) it comes from."""

    name: str
    factory: Factory
    dist: str
    plugin: str


def _role_label(role: str) -> str:
    return role.replace("_", " ")


class _Pluggy(pluggy.PluginManager):
    """Accepts unmarked functions named ``hexa_*`` as hook implementations (like pytest)."""

    def parse_hookimpl_opts(self, plugin: Any, name: str) -> pluggy.HookimplOpts | None:
        opts = super().parse_hookimpl_opts(plugin, name)
        if opts is None and name.startswith(PROJECT + "_"):
            method = getattr(plugin, name, None)
            if inspect.isroutine(method):
                return pluggy.HookimplOpts(
                    wrapper=False, hookwrapper=False, optionalhook=False,
                    tryfirst=False, trylast=False, specname=None,
                )
        return opts


_FOUND: dict[str, tuple[tuple[tuple[str, float], ...], list[md.EntryPoint]]] = {}
"""Per group: the import path with each folder's modification time when its entry points were
last looked for, and what was found then."""


def _entry_points(group: str) -> list[md.EntryPoint]:
    """The installed entry points of ``group``, by name. Reading every distribution's metadata
    takes milliseconds, so they are looked for again only when the import path or a folder on
    it has changed since (a distribution installed or removed changes its folder)."""
    path = tuple((folder, _mtime(folder)) for folder in sys.path)
    found = _FOUND.get(group)
    if found is None or found[0] != path:
        found = _FOUND[group] = (
            path, sorted(md.entry_points(group=group), key=lambda e: e.name))
    return found[1]


def _mtime(folder: str) -> float:
    try:
        return os.stat(folder or ".").st_mtime
    except OSError:
        return -1.0


class PluginManager:
    """hexa's plugins: load them, block them, look up and build role offerings.

    ``PluginManager()`` loads every entry point of group ``hexa``; a plugin that fails to import
    or implements an unknown hook raises :class:`PluginError` naming it (with ``strict=False`` the
    failure is kept in :attr:`failures` and the plugin skipped — what ``hexa plugins`` uses).
    """

    def __init__(
        self, *, block: Iterable[str] = (), entry_points: bool = True, strict: bool = True
    ) -> None:
        self.blocked = frozenset(block)
        self.strict = strict
        self.failures: list[PluginError] = []
        self._pm = _Pluggy(PROJECT)
        self._pm.add_hookspecs(hookspecs)
        self._dists: dict[str, str] = {}
        self._registries: dict[Role, dict[str, PluginEntry]] = {}
        if entry_points:
            self.load_entry_points()

    @property
    def hook(self) -> Any:
        """The pluggy hook relay, for the reporting hooks: ``pm.hook.hexa_run_finished(...)``."""
        return self._pm.hook

    @property
    def plugins(self) -> dict[str, str]:
        """Registered plugin name → distribution."""
        return dict(self._dists)

    def _fail(self, message: str) -> None:
        error = PluginError(message)
        if self.strict:
            raise error
        self.failures.append(error)

    def load_entry_points(self, group: str = PROJECT) -> None:
        """Import and register every entry point in ``group`` that is not blocked."""
        for ep in _entry_points(group):
            if ep.name in self.blocked or self._pm.has_plugin(ep.name):
                continue
            dist = ep.dist.name if ep.dist is not None else "?"
            try:
                module = ep.load()
            except Exception as exc:
                self._fail(
                    f"plugin {ep.name!r} (from {dist}) failed to load: "
                    f"{type(exc).__name__}: {exc}; uninstall it or add {ep.name!r} to "
                    "plugins.block"
                )
                continue
            self.register(module, ep.name, dist=dist)

    def register(self, plugin: object, name: str, *, dist: str = LOCAL_DIST) -> None:
        """Register a plugin object (a module, class or instance) under ``name``.

        Raises PluginError if the name is taken or a hook is unknown or malformed.
        """
        if name in self.blocked:
            return
        if self._pm.has_plugin(name):
            raise PluginError(f"plugin {name!r} is already registered")
        try:
            self._pm.register(plugin, name)
            self._pm.check_pending()
        except (pluggy.PluginValidationError, ValueError) as exc:
            if self._pm.has_plugin(name):
                self._pm.unregister(name=name)
            self._fail(f"plugin {name!r} (from {dist}) is invalid: {exc}")
            return
        self._dists[name] = dist
        self._registries.clear()

    def unregister(self, name: str) -> None:
        self._pm.unregister(name=name)
        self._dists.pop(name, None)
        self._registries.clear()

    # -- registries ------------------------------------------------------------------------

    def _collect(self, role: Role) -> dict[str, PluginEntry]:
        hook = getattr(self._pm.hook, ROLE_HOOKS[role])
        found: dict[str, PluginEntry] = {}
        for impl in hook.get_hookimpls():  # registration order
            plugin = impl.plugin_name
            dist = self._dists.get(plugin, LOCAL_DIST)
            try:
                offered = impl.function()
            except Exception as exc:
                self._fail(f"plugin {plugin!r} (from {dist}) failed in {hook.name}: {exc}")
                continue
            if not isinstance(offered, Mapping):
                self._fail(f"plugin {plugin!r}: {hook.name} must return a mapping name → factory")
                continue
            for name, factory in offered.items():
                if f"{role}:{name}" in self.blocked:
                    continue
                if not isinstance(name, str) or not callable(factory):
                    self._fail(f"plugin {plugin!r}: {hook.name} offers {name!r} without a factory")
                    continue
                if name in found:
                    other = found[name]
                    raise PluginError(
                        f"{_role_label(role)} {name!r} is offered by both {other.plugin!r} "
                        f"({other.dist}) and {plugin!r} ({dist}); block one in plugins.block"
                    )
                found[name] = PluginEntry(name, factory, dist, plugin)
        return found

    def entries(self, role: Role) -> dict[str, PluginEntry]:
        """Every offering of ``role`` by name (cached until plugins change)."""
        if role not in ROLE_HOOKS:
            raise PluginError(f"unknown plugin role {role!r}; roles are {', '.join(ROLES)}")
        if role not in self._registries:
            self._registries[role] = self._collect(role)
        return self._registries[role]

    def registry(self, role: Role) -> dict[str, tuple[Factory, str]]:
        """``{name: (factory, dist_name)}`` of ``role``."""
        return {n: (e.factory, e.dist) for n, e in self.entries(role).items()}

    def names(self, role: Role) -> list[str]:
        return sorted(self.entries(role))

    def factory(self, role: Role, name: str) -> Factory:
        """The factory of ``name``; PluginError listing the available names if unknown."""
        entries = self.entries(role)
        if name not in entries:
            available = ", ".join(sorted(entries)) or "none installed"
            raise PluginError(f"unknown {_role_label(role)} {name!r} (available: {available})")
        return entries[name].factory

    def create(self, role: Role, name: str, /, **kwargs: Any) -> Any:
        """Build ``name`` of ``role`` with keyword arguments."""
        return self.factory(role, name)(**kwargs)

    def listing(self) -> dict[str, list[dict[str, str]]]:
        """Role → ``[{"name", "dist"}]``, sorted; what ``hexa plugins --json`` prints."""
        return {
            role: [{"name": e.name, "dist": e.dist} for _, e in sorted(self.entries(role).items())]
            for role in ROLES
        }
