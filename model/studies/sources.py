"""The random sources a learner can draw from: its own LFSR (:mod:`model.lfsr`) or a strong
generator, numpy's PCG64 (:class:`Pcg64Source`), compared by :mod:`model.studies.random_source`."""

import numpy as np

from model.params import ParamError

__all__ = ["SOURCES", "Pcg64Source", "make_source"]

#: The sources compared: the core's LFSR and the strong generator.
SOURCES = ("lfsr", "pcg64")


class Pcg64Source:
    """A strong random source: numpy's PCG64, seeded from a run's seed.

    Each draw takes the next 64-bit output and returns its top ``k`` bits, so draw ``t`` is
    output ``t`` whatever the widths drawn before it. The seed goes in through a
    :class:`numpy.random.SeedSequence` of ``[SALT, seed]``: a stream of its own, apart from
    ``numpy.random.default_rng(seed)`` (which gives MMRL its initial noise) and from the
    world's ``random.Random(seed)``.

    Parameters
    ----------
    seed : int
        The run's seed, 0 or more.
    block : int
        Outputs fetched from numpy at a time (one call per draw would cost more than the
        learner's step).
    """

    SALT = 0x52534E44

    def __init__(self, seed, block=1024):
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise ValueError(f"seed={seed!r}: must be an integer, 0 or more")
        self._gen = np.random.PCG64(np.random.SeedSequence([self.SALT, seed]))
        self._block = block
        self._buf = []

    def draw(self, k):
        """The next ``k`` random bits (1 to 64) as an int."""
        if not 1 <= k <= 64:
            raise ValueError(f"a PCG64 draw takes 1 to 64 bits, not {k}")
        buf = self._buf
        if not buf:
            # reversed, so that pop() takes them in order
            buf = self._buf = self._gen.random_raw(self._block)[::-1].tolist()
        return buf.pop() >> (64 - k)


def make_source(name, seed):
    """The random source ``name`` (one of :data:`SOURCES`) of the run ``seed``, as the
    learners take it: None for ``"lfsr"`` (the learner's own LFSR from the seed), a
    :class:`Pcg64Source` for ``"pcg64"``."""
    if name == "lfsr":
        return None
    if name == "pcg64":
        return Pcg64Source(seed)
    raise ParamError(f"random source {name!r}: must be one of {', '.join(SOURCES)}")
