"""Run recordings (MCAP) and their summaries."""

from __future__ import annotations

from hexa.telemetry.recorder import McapRecorder, Sink, SinkGroup, record_events
from hexa.telemetry.summary import RecordedMessage, Recording, format_summary, summarize

__all__ = [
    "McapRecorder",
    "RecordedMessage",
    "Recording",
    "Sink",
    "SinkGroup",
    "format_summary",
    "record_events",
    "summarize",
]
