"""The suite's two tiers.

``make test`` runs the quick tier: every test, each at a size that keeps the whole suite to
a few minutes. ``make test-long`` (``pytest --tier long``, or ``RP_TEST_TIER=long``) runs
every test at its full size, and the tests marked ``long`` that only make sense at full
size. A test picks its size with the ``tier`` fixture::

    def test_something(tier):
        steps = tier.pick(quick=1500, long=20000)

Verilator builds for the cocotb testbenches skip the C++ optimisation here
(``sim.runner.QUICK_BUILD_ENV``): the build costs about a third less CPU.
"""

import os

import pytest

from sim.runner import QUICK_BUILD_ENV

TIERS = ("quick", "long")


def pytest_addoption(parser):
    parser.addoption("--tier", choices=TIERS, default=os.environ.get("RP_TEST_TIER", "quick"),
                     help="quick (make test, the default) or long (make test-long: full "
                          "sizes, and the tests marked long); also RP_TEST_TIER")


def pytest_configure(config):
    config.addinivalue_line("markers", "long: runs only in the long tier (make test-long)")
    # the cocotb testbenches' Verilator builds without C++ optimisation (sim.runner)
    os.environ[QUICK_BUILD_ENV] = "1"
    if config.getoption("--tier") not in TIERS:
        raise pytest.UsageError(f"--tier / RP_TEST_TIER: must be one of {', '.join(TIERS)}")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--tier") == "long":
        return
    quick = [item for item in items if "long" not in item.keywords]
    if len(quick) < len(items):
        config.hook.pytest_deselected(items=[i for i in items if "long" in i.keywords])
        items[:] = quick


class Tier:
    """Which tier runs, and the size a test takes in it."""

    def __init__(self, name):
        self.name = name
        self.long = name == "long"

    def pick(self, *, quick, long):
        """``quick`` in the quick tier, ``long`` in the long one."""
        return long if self.long else quick


@pytest.fixture(scope="session")
def tier(pytestconfig):
    return Tier(pytestconfig.getoption("--tier"))
