"""Byte transports under the bus actor, found by name through the ``hexa.transports`` group."""
