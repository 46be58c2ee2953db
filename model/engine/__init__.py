"""Engines that run many runs of the golden model at once, bit-exact with it."""
