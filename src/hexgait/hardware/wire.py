"""The timing of a half-duplex serial bus: what a pseudo-terminal, which carries bytes at once, does not have.

Each byte takes 10 bits on the wire (start bit, 8 data bits, stop bit: 10 / baud s), and the line carries one packet
at a time. An instruction is complete when its last byte has arrived; a status packet leaves after the servo's
Return Delay Time, once the line is free, and reaches the host when its last byte has. So the bytes of a control
tick cost the time they would on a real bus, and a driver that would overrun it overruns here too.
"""

from __future__ import annotations

import math

from hexgait.errors import HexgaitError

BITS_PER_BYTE = 10  # start, 8 data, stop: Dynamixel's 8N1 framing


class Wire:
    """The line at ``baud`` bits/s: when each packet's last byte arrives (``time.monotonic`` seconds)."""

    def __init__(self, baud: float) -> None:
        if not (math.isfinite(baud) and baud > 0):
            raise HexgaitError(f"baud rate {baud:g}: must be a finite number > 0")
        self.baud = baud
        self._free = -math.inf  # when the last packet's last byte arrives

    def carry(self, size: int, ready: float) -> float:
        """When a packet of ``size`` bytes, ready to leave at ``ready``, has its last byte across: it starts once the
        packets before it are through."""
        self._free = max(ready, self._free) + size * BITS_PER_BYTE / self.baud
        return self._free
