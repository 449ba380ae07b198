"""The layers point one way: each module imports only its own layer and those below it.

``LAYERS`` lists them from the bottom up, by module prefix (the longest prefix names a
module's layer). Every import counts, at module level, inside functions and under
``TYPE_CHECKING`` alike: a type-only import is still a dependency a reader has to follow.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = {"hexa": ROOT / "hexa", "hexa_plugins": ROOT / "plugins" / "hexa_plugins"}

LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("foundation", ("hexa.errors", "hexa.clock", "hexa.log", "hexa.events", "hexa.hookspecs",
                    "hexa.plugins")),
    ("servo data", ("hexa.servo.table", "hexa.servo.model", "hexa.servo.models",
                    "hexa.servo.registry")),  # control tables and models: plain data
    ("protocol", ("hexa.protocol",)),
    ("description", ("hexa.config.robot", "hexa.config.sim", "hexa.config.models",
                     "hexa.config.imu", "hexa.config.docs", "hexa.faults")),
    ("servo models", ("hexa.servo",)),
    ("emulator", ("hexa.emulator",)),
    ("transports", ("hexa.transports",)),
    ("sensors", ("hexa.imu",)),
    ("bus", ("hexa.bus",)),
    ("kinematics", ("hexa.kinematics",)),
    ("configuration", ("hexa.config",)),
    ("twin", ("hexa.sim",)),
    ("telemetry", ("hexa.telemetry",)),
    ("control", ("hexa.runtime.control_loop", "hexa.runtime.joints", "hexa.runtime.odometry",
                 "hexa.runtime.realtime", "hexa.runtime.backend", "hexa.runtime.tick_slack")),
    ("gaits", ("hexa.gaits",)),
    ("robot", ("hexa.runtime", "hexa")),  # "hexa": the package's own __init__ (the library API)
    ("plugins", ("hexa_plugins",)),
    ("tools", ("hexa.calibration", "hexa.doctor", "hexa.render", "hexa.experiments",
               "hexa.export")),
    ("front ends", ("hexa.teleop", "hexa.ros", "hexa.live")),
    ("benchmarks", ("hexa.bench",)),
    ("command line", ("hexa.cli",)),
)
"""From the bottom up. The benchmarks sit under the command line alone: nothing else may
import them. A new module or package names its layer here."""
EXACT = frozenset({"hexa"})
"""Prefixes that name one module only (``hexa`` is the package's ``__init__``, not all of it)."""


@dataclass(frozen=True)
class UpwardImport:
    module: str
    line: int
    target: str
    module_layer: str
    target_layer: str

    def __str__(self) -> str:
        return (f"{self.module}:{self.line} imports {self.target} "
                f"({self.module_layer} -> {self.target_layer})")


def layer_of(module: str, layers: Sequence[tuple[str, Sequence[str]]] = LAYERS) -> int:
    """Index in ``layers`` of ``module``'s layer (longest matching prefix)."""
    best, best_len = -1, -1
    for index, (_, prefixes) in enumerate(layers):
        for prefix in prefixes:
            inside = module.startswith(prefix + ".") and prefix not in EXACT
            if (module == prefix or inside) and len(prefix) > best_len:
                best, best_len = index, len(prefix)
    if best < 0:
        raise LookupError(f"{module} is in no layer")
    return best


def modules(sources: dict[str, Path]) -> Iterator[tuple[str, Path]]:
    """Every module of the packages in ``sources`` (package name → its directory)."""
    for package, directory in sources.items():
        for path in sorted(directory.rglob("*.py")):
            parts = (package, *path.relative_to(directory).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            yield ".".join(parts), path


def imports(module: str, path: Path, known: set[str]) -> Iterator[tuple[int, str]]:
    """(line, imported module) of every import in ``path`` of a module in ``known``
    (``from pkg import name`` counts as ``pkg.name`` when that is a module)."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            for alias in node.names:
                name = f"{base}.{alias.name}"
                yield node.lineno, name if name in known else base


def upward_imports(
    sources: dict[str, Path] = SOURCES,
    layers: Sequence[tuple[str, Sequence[str]]] = LAYERS,
) -> list[UpwardImport]:
    """Every import in ``sources`` of a module in a higher layer than its importer's."""
    found = dict(modules(sources))
    known = set(found)
    upward = []
    for module, path in found.items():
        own = layer_of(module, layers)
        for line, target in imports(module, path, known):
            if target.split(".")[0] not in sources:
                continue
            other = layer_of(target, layers)
            if other > own:
                upward.append(UpwardImport(module, line, target, layers[own][0], layers[other][0]))
    return upward


def test_every_import_points_down_or_within_its_layer() -> None:
    found = upward_imports()
    assert not found, "upward imports:\n" + "\n".join(map(str, found))


def test_every_module_is_in_a_layer() -> None:
    for module, _ in modules(SOURCES):
        layer_of(module)


def _tree(tmp_path: Path, files: dict[str, str]) -> dict[str, Path]:
    for name, text in files.items():
        path = tmp_path / "hexa" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return {"hexa": tmp_path / "hexa"}


@pytest.mark.parametrize("statement", [
    "from hexa.bench.cycle import bench_cycle",
    "import hexa.bench",
    "from hexa import bench",
    "from ..bench import cycle",
    "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from hexa.bench import cycle",
    "def f():\n    from hexa.bench.cycle import bench_cycle",
])
def test_the_check_finds_an_upward_import_however_it_is_written(
    tmp_path: Path, statement: str
) -> None:
    sources = _tree(tmp_path, {
        "__init__.py": "", "bench/__init__.py": "", "bench/cycle.py": "bench_cycle = 1\n",
        "runtime/__init__.py": "", "runtime/runner.py": statement + "\n",
    })
    found = upward_imports(sources)
    assert [(f.module, f.module_layer, f.target_layer) for f in found] == [
        ("hexa.runtime.runner", "robot", "benchmarks")
    ]


def test_the_check_passes_downward_and_sideways_imports(tmp_path: Path) -> None:
    sources = _tree(tmp_path, {
        "__init__.py": "", "bench/__init__.py": "from hexa.runtime import runner\n",
        "bench/cycle.py": "from hexa.bench import runner_of\nfrom . import sim\n",
        "bench/sim.py": "", "runtime/__init__.py": "", "runtime/runner.py": "import asyncio\n",
    })
    assert upward_imports(sources) == []
