"""The rate of reach achievement R over the last K trials (spec section 2)."""

__all__ = ["RateCounter"]


class RateCounter:
    """Outcomes of the last ``k`` finished trials and how many trials have finished since the
    last clear (up to ``k``).

    R is below Rg when the window is full and fewer than ``threshold`` (``ceil(Rg * K)``,
    :attr:`model.params.Params.rate_count_threshold`) of its trials succeeded; until K trials
    have finished since a clear, R counts as not below.
    """

    def __init__(self, k, threshold):
        self.k = k
        self.threshold = threshold
        self.window = 0  # newest outcome in bit 0
        self.filled = 0

    def record(self, success):
        """Shift in one trial outcome; return whether R is now below Rg."""
        self.window = ((self.window << 1) | bool(success)) & ((1 << self.k) - 1)
        if self.filled < self.k:
            self.filled += 1
        return self.below

    @property
    def count(self):
        return bin(self.window).count("1")

    @property
    def below(self):
        return self.filled == self.k and self.count < self.threshold

    def clear(self):
        self.window = 0
        self.filled = 0
