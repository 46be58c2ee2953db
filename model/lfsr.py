"""The learner's random source: a 31-bit Fibonacci LFSR, reproduced bit for bit by the core.

The bit stream obeys ``s[n] = s[n-31] XOR s[n-28]`` (characteristic polynomial
``x^31 + x^3 + 1``, primitive, period ``2**31 - 1``). The 31-bit register holds the last 31
bits, the newest in bit 0. A draw of ``k <= 28`` bits advances the stream by ``k`` bits at once
(in hardware a single clock, XOR wiring only) and returns them as a ``k``-bit word whose most
significant bit is the oldest of the ``k``.
"""

__all__ = ["WIDTH", "TAP", "MASK", "Lfsr", "seed_state"]

WIDTH = 31
TAP = 28
MASK = (1 << WIDTH) - 1
MAX_DRAW = TAP


def seed_state(seed):
    """The register value a run's integer ``seed`` starts from: a 32-bit integer hash of the
    seed (the finaliser of MurmurHash3), cut to 31 bits, and 1 where that would be 0."""
    x = (seed * 0x9E3779B1 + 0x7F4A7C15) & 0xFFFFFFFF
    x ^= x >> 16
    x = (x * 0x85EBCA6B) & 0xFFFFFFFF
    x ^= x >> 13
    x = (x * 0xC2B2AE35) & 0xFFFFFFFF
    x ^= x >> 16
    return (x & MASK) or 1


class Lfsr:
    """The LFSR. ``state`` is the register; it must not be 0."""

    def __init__(self, state):
        if not 0 < state <= MASK:
            raise ValueError(f"LFSR state {state:#x} must be a nonzero {WIDTH}-bit value")
        self.state = state

    def draw(self, k):
        """Advance by ``k`` bits and return them (oldest in the most significant bit)."""
        if not 1 <= k <= MAX_DRAW:
            raise ValueError(f"an LFSR draw takes 1 to {MAX_DRAW} bits, not {k}")
        r = self.state
        new = ((r >> (WIDTH - k)) ^ (r >> (TAP - k))) & ((1 << k) - 1)
        self.state = ((r << k) | new) & MASK
        return new

