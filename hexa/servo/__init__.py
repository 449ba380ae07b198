"""The AX-12A's dynamics: compliance position controller, motor and gearbox, thermal model."""

from __future__ import annotations

from hexa.servo.ax12 import AX12Bank, quantize_slope
from hexa.servo.shaft import DynamicShaft, StatusPublisher, dynamic_chain

__all__ = ["AX12Bank", "DynamicShaft", "StatusPublisher", "dynamic_chain", "quantize_slope"]
