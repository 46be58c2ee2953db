"""The board tops: :class:`BoardTop` puts :class:`hdl.link.host_link.HostLink` on an
``amaranth-boards`` platform: the board's clock, its reset button (synchronised), its UART
pins and LEDs. :data:`BOARDS` names the boards and what each holds.

On the ECP5 boards (ULX3S) the whole closed loop is on the chip (the look-ahead core and the
maze world); on the iCEBreaker (iCE40 UP5K) the core alone, the world on the host: the closed
loop's five read ports make its Q-table flip-flops on iCE40 (21,875 LUT4s, four times the
UP5K's 5,280; ``docs/synthesis.md``), while the plain core fits. The bitstreams and the
programming are :mod:`flow.board`'s.
"""

import importlib

from amaranth.hdl import DomainRenamer, Module, ResetInserter, Signal
from amaranth.lib import wiring
from amaranth.lib.cdc import FFSynchronizer

from model.params import ParamError

from .host_link import HostLink, check_link
from .uart import divisor_for

__all__ = ["BOARDS", "CLOCK_DIVIDE", "MULTI_LANES", "MULTI_LEARNERS", "DESIGNS",
           "REFUSED_LED_S", "check_board", "check_design", "platform_for", "BoardTop"]

#: board name: (amaranth-boards module, platform class, world on the chip, reset button,
#: openFPGALoader's board name, bitstream suffix)
BOARDS = {
    "icebreaker": ("amaranth_boards.icebreaker", "ICEBreakerPlatform", False,
                   ("button", 0), "ice40_generic", "bin"),
    "ulx3s-25f": ("amaranth_boards.ulx3s", "ULX3S_25F_Platform", True,
                  ("button_fire", 0), "ulx3s", "bit"),
    "ulx3s-85f": ("amaranth_boards.ulx3s", "ULX3S_85F_Platform", True,
                  ("button_fire", 0), "ulx3s", "bit"),
}

#: The board's clock is divided by this for the learner and the link: the iCEBreaker's
#: 12 MHz by 2 (the core on the UP5K routes at about 11 MHz: 11.24 MHz measured with the
#: link, so 12 MHz is not met), the ULX3S's 25 MHz not at all.
CLOCK_DIVIDE = {"icebreaker": 2, "ulx3s-25f": 1, "ulx3s-85f": 1}

#: The many-learner build's lanes of :data:`MULTI_LEARNERS` learners on each ECP5 board
#: (``docs/synthesis.md``: a lane is about 2,500 LUT4s, 4,760 flip-flops, 6 block RAMs).
MULTI_LANES = {"ulx3s-25f": 2, "ulx3s-85f": 4}
MULTI_LEARNERS = 16

#: The designs a board top carries: one learner (``HostLink``), or many (``SweepLink``).
DESIGNS = ("single", "multi")

#: LED stretch: a refused frame lights its LED this many clocks (about 0.2 s).
REFUSED_LED_S = 0.2


def check_board(name):
    """The :data:`BOARDS` entry of ``name``; an unknown board is a
    :class:`~model.params.ParamError`."""
    if name not in BOARDS:
        raise ParamError(f"board {name!r}: must be one of {', '.join(BOARDS)}")
    return BOARDS[name]


def check_design(board, design):
    """Refuse, with a :class:`~model.params.ParamError`, a design the board does not
    carry (the many-learner build is the ECP5 boards')."""
    check_board(board)
    if design not in DESIGNS:
        raise ParamError(f"design {design!r}: must be one of {', '.join(DESIGNS)}")
    if design == "multi" and board not in MULTI_LANES:
        raise ParamError(f"design multi: the many-learner build is the ECP5 boards' "
                         f"({', '.join(MULTI_LANES)}), not {board}'s")
    return design


def platform_for(name):
    """The ``amaranth-boards`` platform of board ``name``; refused with a
    :class:`~model.params.ParamError` when amaranth-boards is not installed."""
    module, cls, *_ = check_board(name)
    try:
        return getattr(importlib.import_module(module), cls)()
    except ImportError:
        raise ParamError("amaranth-boards is not installed: pip install amaranth-boards "
                         "(the project's 'board' extra; make bitstream installs it)") from None


class BoardTop(wiring.Component):
    """The host link on a board.

    Parameters
    ----------
    board : str
        A key of :data:`BOARDS`.
    params : model.params.Params
    baud : int
        The UART's rate (the divisor is the board's clock over it, within 2%).
    clock_hz : float
        The board's clock.
    design : str
        ``"single"``: one learner (:class:`HostLink`); ``"multi"``: the many-learner build
        (:class:`hdl.link.sweep_link.SweepLink`, :data:`MULTI_LANES` lanes of
        :data:`MULTI_LEARNERS`), the ECP5 boards only.

    The LEDs (as many as the board has; ``docs/board.md``): the learner's mode (2 bits),
    the RPs stored (saturating), a command running, and a refused frame or the core's
    error. No ports of its own: the pins are the platform's resources.
    """

    def __init__(self, board, params, baud, clock_hz, design="single"):
        _, _, self.world_on_chip, self.button, _, _ = check_board(board)
        self.design = check_design(board, design)
        self.board = board
        self.params = params
        self.divide = CLOCK_DIVIDE[board]
        self.clock_hz = clock_hz / self.divide      # the learner's and the link's clock
        self.divisor = divisor_for(self.clock_hz, baud)
        check_link(params, self.world_on_chip)
        super().__init__({})

    def elaborate(self, platform):
        m = Module()
        button = platform.request(*self.button)
        pressed = Signal()
        domain = "sync"
        if self.divide == 2:
            # a clock at half the board's: a toggle flip-flop onto a global buffer, its
            # frequency given to nextpnr; reset from the platform's (power-on) reset and
            # the button, synchronised to it
            from amaranth.hdl import ClockDomain, ClockSignal, Instance, ResetSignal
            from amaranth.lib.cdc import ResetSynchronizer
            domain = "slow"
            toggle = Signal()
            m.d.sync += toggle.eq(~toggle)
            slow_clk = Signal(name="slow_clk")
            m.submodules.slow_gb = Instance("SB_GB", i_USER_SIGNAL_TO_GLOBAL_BUFFER=toggle,
                                            o_GLOBAL_BUFFER_OUTPUT=slow_clk)
            m.domains.slow = ClockDomain("slow")
            m.d.comb += ClockSignal("slow").eq(slow_clk)
            platform.add_clock_constraint(slow_clk, self.clock_hz)
            m.submodules.slow_rst = ResetSynchronizer(ResetSignal("sync") | button.i,
                                                      domain="slow")
            m.submodules.button_sync = FFSynchronizer(button.i, pressed, o_domain="slow")
        else:
            m.submodules.button_sync = FFSynchronizer(button.i, pressed)
        if self.design == "multi":
            from .sweep_link import SweepLink
            link = SweepLink(self.params, self.divisor, MULTI_LEARNERS,
                             MULTI_LANES[self.board])
        else:
            link = HostLink(self.params, self.world_on_chip, self.divisor)
        m.submodules.link = DomainRenamer(domain)(ResetInserter(pressed)(link))
        uart = platform.request("uart", 0)
        m.d.comb += [link.rx.eq(uart.rx.i), uart.tx.o.eq(link.tx)]

        stretch = int(self.clock_hz * REFUSED_LED_S)
        lit = Signal(range(stretch + 1))
        with m.If(link.refused):
            m.d[domain] += lit.eq(stretch)
        with m.Elif(lit != 0):
            m.d[domain] += lit.eq(lit - 1)
        if self.design == "multi":
            # the ULX3S's eight: a batch runs (0), it is done (1), a slot's records stream
            # (2), a command running (6), a refused frame (7)
            bits = [link.running, link.finished, link.tracing, 0, 0, 0, link.busy, lit != 0]
            for i, b in enumerate(bits):
                m.d.comb += platform.request("led", i).o.eq(b)
            return m
        n_rps = Signal(3)
        m.d.comb += n_rps.eq(link.n_rps if len(link.n_rps) <= 3 else
                             (link.n_rps > 7).replicate(3) | link.n_rps[:3])
        if self.board == "icebreaker":
            # on the board: red (led 0) refused/error, green (led 1) busy; on the break-off
            # PMOD (leds 2 to 6): mode (2 bits) and RPs (3 bits)
            platform.add_resources(platform.break_off_pmod)
            bits = [(lit != 0) | link.error, link.busy, link.mode[0], link.mode[1],
                    n_rps[0], n_rps[1], n_rps[2]]
        else:
            # the ULX3S's eight: mode (0, 1), RPs (2 to 5), busy (6), refused/error (7)
            rps = Signal(4)
            m.d.comb += rps.eq(link.n_rps)
            bits = [link.mode[0], link.mode[1], rps[0], rps[1], rps[2], rps[3], link.busy,
                    (lit != 0) | link.error]
        for i, b in enumerate(bits):
            m.d.comb += platform.request("led", i).o.eq(b)
        return m
