"""Amaranth learner core (issue 3)."""
