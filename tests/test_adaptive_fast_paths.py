"""The adaptive gait's per-tick short cuts against what they replace."""

from __future__ import annotations

from hexa_plugins.gaits.adaptive_safety import _OVERLOAD

from hexa.protocol.errors import ErrorFlag


def test_the_overload_watchs_plain_int_bit_is_the_flags_bit() -> None:
    for byte in range(256):
        assert bool(byte & _OVERLOAD) == bool(byte & ErrorFlag.OVERLOAD), byte
