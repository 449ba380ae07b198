"""Logging through structlog: a readable console on a terminal, JSON lines otherwise.

Call :func:`configure` once at start-up (the CLI does); library code just does
``log = hexa.log.get_logger(__name__)`` and ``log.info("stood_up", height_m=0.09)``.
Log lines go to stderr, keeping stdout for results (``--json``).
"""

from __future__ import annotations

import logging
import sys
from typing import Any, Literal, TextIO

import structlog

Format = Literal["auto", "console", "json"]


def configure(
    level: int | str = logging.INFO, *, fmt: Format = "auto", stream: TextIO | None = None
) -> None:
    """Route structlog (and stdlib logging) to ``stream`` (default stderr).

    ``fmt="auto"`` picks the console renderer when the stream is a terminal, JSON otherwise.
    Timestamps are wall-clock ISO times; a run's loop time goes in a ``t`` field where it matters.
    """
    out = stream if stream is not None else sys.stderr
    if isinstance(level, str):
        level = logging.getLevelNamesMapping().get(level.upper(), logging.INFO)
    console = fmt == "console" or (fmt == "auto" and out.isatty())
    renderer: Any = (
        structlog.dev.ConsoleRenderer(colors=out.isatty()) if console
        else structlog.processors.JSONRenderer()
    )
    processors: list[Any] = [
        structlog.contextvars.merge_contextvars,
        structlog.processors.add_log_level,
        structlog.processors.TimeStamper(fmt="iso", utc=True),
    ]
    if not console:
        processors += [structlog.processors.dict_tracebacks]
    structlog.configure(
        processors=[*processors, renderer],
        wrapper_class=structlog.make_filtering_bound_logger(level),
        logger_factory=structlog.PrintLoggerFactory(file=out),
        cache_logger_on_first_use=False,
    )
    handler = logging.StreamHandler(out)
    handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(level)


def get_logger(name: str | None = None, **context: Any) -> Any:
    """A structlog logger bound to ``logger=name`` and any extra context."""
    logger = structlog.get_logger()
    return logger.bind(logger=name, **context) if name else logger.bind(**context)
