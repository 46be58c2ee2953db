"""The designs that :mod:`flow.synth` synthesizes, and the wrappers that put them on a
package's pins.

:data:`DESIGNS` names them (``core``: :class:`hdl.core.learner_core.LearnerCore` alone,
``closed_loop``: :class:`hdl.world.closed_loop.ClosedLoop`, the core and the hardware maze
world, ``multi_loop``: :class:`hdl.multi.loop.MultiLoop`, P such loops interleaved), each
with its harness, :class:`CoreHarness`, :class:`LoopHarness` or :class:`MultiHarness`:
inputs come straight from pins, wide outputs are XOR-folded (:func:`fold`) into a few pins,
and nothing is registered.
:func:`design_verilog` is the Verilog the flow hands to Yosys; :func:`check_design` refuses
what a design cannot be built for before any of it. No tools are run here.
"""

from amaranth.back import verilog
from amaranth.hdl import Cat, Module, Signal, Value
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.core.learner_core import LearnerCore, check_params
from model.lfsr import seed_state

__all__ = ["fold", "CoreHarness", "LoopHarness", "MultiHarness", "DESIGNS", "check_design",
           "design_folder", "design_learners", "design_verilog"]


def fold(value, width):
    """XOR-fold ``value`` into ``width`` bits: bit ``i`` is the parity of the bits
    ``i, i + width, i + 2*width, ...``. Every input bit reaches an output, so synthesis
    keeps the logic that drives it."""
    return Cat(*(value[i::width].xor() for i in range(width)))


def _pin_seed(pins, salt):
    """A 31-bit seed from a few pins: bit ``i`` is ``pins[i % len(pins)]`` XOR bit ``i`` of
    a constant (the model's seed of ``salt``), so the seed load is real logic, not a
    constant, and it is nonzero with the pins low."""
    base = seed_state(salt)
    return Cat(*(pins[i % len(pins)] ^ ((base >> i) & 1) for i in range(31)))


class CoreHarness(wiring.Component):
    """The learner core on a package's pins (31 user IOs, so it fits the UP5K's sg48).

    The observation stream, the action stream's ready and the trace stream's ready come
    from pins, and the action, the valids and the observation's ready go to pins. The
    learner code comes from 2 pins, the seed is made from the same 2 pins and a constant
    (:func:`_pin_seed`). The two read-back ports share a 5-pin address. The trace payload,
    the read-back data and the status outputs are XOR-folded (:func:`fold`) into 4, 2 and
    1 pins. Nothing is registered: the design's registers are the core's.

    Parameters
    ----------
    params : model.params.Params
    """

    def __init__(self, params):
        self.params = params
        sb = params.state_bits
        super().__init__({
            "obs_valid": In(1), "obs_state": In(sb), "obs_reward": In(1), "obs_end": In(1),
            "action_ready": In(1), "trace_ready": In(1), "learner": In(2), "rb_addr": In(sb),
            "obs_ready": Out(1), "action_valid": Out(1), "action": Out(2),
            "trace_valid": Out(1), "idle": Out(1), "trace_fold": Out(4), "rb_fold": Out(2),
            "status_fold": Out(1),
        })

    def elaborate(self, platform):
        m = Module()
        m.submodules.core = core = LearnerCore(self.params)
        m.d.comb += [
            core.obs.valid.eq(self.obs_valid),
            core.obs.payload.eq(Cat(self.obs_state, self.obs_reward, self.obs_end)),
            core.action.ready.eq(self.action_ready), core.trace.ready.eq(self.trace_ready),
            core.learner.eq(self.learner), core.seed.eq(_pin_seed(self.learner, 0)),
            core.q_rb_addr.eq(self.rb_addr), core.rp_rb_addr.eq(self.rb_addr),
            self.obs_ready.eq(core.obs.ready), self.action_valid.eq(core.action.valid),
            self.action.eq(core.action.payload), self.trace_valid.eq(core.trace.valid),
            self.idle.eq(core.idle),
            self.trace_fold.eq(fold(core.trace.payload.as_value(), 4)),
            self.rb_fold.eq(fold(Cat(core.q_rb_data.as_value(), core.rp_rb_data.as_value()), 2)),
            self.status_fold.eq(fold(Cat(core.cursor, core.n_rps, core.mode), 1)),
        ]
        return m


class LoopHarness(wiring.Component):
    """The closed loop on pins: the learner code from 2 pins, both seeds made from them
    (:func:`_pin_seed`, different constants), the trace's valid on a pin and its payload
    (the maze included) XOR-folded into 6 pins.

    Parameters
    ----------
    params : model.params.Params
    nc : int
        Steps between maze draws.
    mazes : sequence of Maze, optional
        The world's mazes (default: the project's six).
    """

    def __init__(self, params, nc=1000, mazes=None):
        self.params = params
        self.nc = nc
        self.mazes = mazes
        super().__init__({"learner": In(2), "trace_valid": Out(1), "trace_fold": Out(6)})

    def elaborate(self, platform):
        from hdl.world.closed_loop import ClosedLoop
        loop = ClosedLoop(self.params, self.nc, self.mazes)    # refused before any Module
        m = Module()
        m.submodules.loop = loop
        m.d.comb += [
            loop.learner.eq(self.learner), loop.seed.eq(_pin_seed(self.learner, 0)),
            loop.world_seed.eq(_pin_seed(self.learner, 1)),
            self.trace_valid.eq(loop.trace.valid),
            self.trace_fold.eq(fold(loop.trace.payload.as_value(), 6)),
        ]
        return m


class MultiHarness(wiring.Component):
    """The multi-learner loop (L lanes of P learners: :class:`hdl.multi.lanes.MultiLanes`,
    or :class:`hdl.multi.loop.MultiLoop` for one lane) on pins: a configuration write
    (enable, address, the learner code from 2 pins, both seeds made from them and the
    address by :func:`_pin_seed`, Nc from the address pins), ``start``, and each lane's
    trace valid and payload (learner index and record) XOR-folded together into 6 pins,
    ``running`` and the error bits folded into 1.

    Parameters
    ----------
    params : model.params.Params
    learners : int
        P, each lane's.
    lanes : int
    mazes : sequence of Maze, optional
    """

    def __init__(self, params, learners, lanes=1, mazes=None):
        from hdl.multi.lanes import MultiLanes
        from hdl.multi.loop import MultiLoop
        # refused before any Module
        self.loop = (MultiLoop(params, learners, mazes) if lanes == 1
                     else MultiLanes(params, learners, lanes, mazes))
        self.lanes = lanes
        ab = (learners * lanes - 1).bit_length()
        super().__init__({"cfg_we": In(1), "cfg_addr": In(ab), "learner": In(2),
                          "start": In(1), "trace_fold": Out(6), "status_fold": Out(1)})

    def elaborate(self, platform):
        m = Module()
        m.submodules.loop = loop = self.loop
        pins = Cat(self.learner, self.cfg_addr)
        traces = [loop.trace] if self.lanes == 1 else list(loop.trace)
        m.d.comb += [
            loop.cfg_we.eq(self.cfg_we), loop.cfg_addr.eq(self.cfg_addr),
            loop.cfg.learner.eq(self.learner), loop.cfg.seed.eq(_pin_seed(pins, 0)),
            loop.cfg.world_seed.eq(_pin_seed(pins, 1)),
            loop.cfg.nc.eq(Cat(self.cfg_addr, 1) << 7),
            loop.start.eq(self.start),
            self.trace_fold.eq(fold(Cat(*(Cat(t.payload.as_value(), t.valid)
                                          for t in traces)), 6)),
            self.status_fold.eq(fold(Cat(loop.running, loop.errors), 1)),
        ]
        return m


def _closed_loop(params, nc, mazes, learners=None, lanes=None):
    from hdl.world.closed_loop import ClosedLoop
    return ClosedLoop(params, nc, mazes)


def _multi_loop(params, nc, mazes, learners=None, lanes=None):
    from hdl.multi.lanes import MultiLanes
    from hdl.multi.loop import DEPTH, MultiLoop
    p_count = DEPTH if learners is None else learners
    if lanes is None or lanes == 1:
        return MultiLoop(params, p_count, mazes)
    return MultiLanes(params, p_count, lanes, mazes)


def _multi_harness(params, nc, mazes, learners=None, lanes=None):
    from hdl.multi.loop import DEPTH
    return MultiHarness(params, DEPTH if learners is None else learners,
                        1 if lanes is None else lanes, mazes)


#: design: (the design itself, its top name; its harness), each made of
#: ``(params, nc, mazes, learners, lanes)`` (the core takes neither Nc nor mazes, only the
#: multi-learner loop takes ``learners`` a lane, None for ``hdl.multi.loop.DEPTH``, and
#: ``lanes``, None for 1; it takes Nc at run time)
DESIGNS = {
    "core": (lambda p, nc, mazes, learners=None, lanes=None: LearnerCore(p), "learner_core",
             lambda p, nc, mazes, learners=None, lanes=None: CoreHarness(p)),
    "closed_loop": (_closed_loop, "closed_loop",
                    lambda p, nc, mazes, learners=None, lanes=None: LoopHarness(p, nc, mazes)),
    "multi_loop": (_multi_loop, "multi_loop", _multi_harness),
}


def design_learners(design, learners=None, lanes=None):
    """How many learners ``design`` runs: 1 but for the multi-learner loop (P x L)."""
    if design != "multi_loop":
        return 1
    from hdl.multi.loop import DEPTH
    return (DEPTH if learners is None else learners) * (1 if lanes is None else lanes)


def design_folder(design, learners=None, lanes=None):
    """The folder name of ``design``'s build: the multi-learner loop's says its learners a
    lane and its lanes (``multi_loop-16x2``), so builds of other sizes do not share one."""
    if design != "multi_loop":
        return design
    from hdl.multi.loop import DEPTH
    return f"{design}-{DEPTH if learners is None else learners}x{1 if lanes is None else lanes}"


def check_design(design, params, nc=1000, mazes=None, learners=None, lanes=None):
    """Refuse, with the :class:`~model.params.ParamError` of the design's own checks, what
    ``design`` cannot be built for: the core's parameters
    (:func:`hdl.core.learner_core.check_params`), and the design's constructor's (for the
    closed loop, its mazes: the grid of ``params``, at most as many as the trace's maze
    field names). Nothing is elaborated, so this takes no time; call it before any build."""
    check_params(params)
    make, _, _ = DESIGNS[design]
    # only a check: the design is not used (no UnusedElaboratable warning for it)
    make(params, nc, mazes, learners, lanes)._MustUse__silence = True


def design_verilog(design, params, nc=1000, harness=True, mazes=None, learners=None,
                   lanes=None):
    """Verilog of a design (top ``top`` with the harness, else its own name); ``mazes``
    are the closed loop's world (default: the project's six)."""
    make, name, make_harness = DESIGNS[design]
    top = (make_harness(params, nc, mazes, learners, lanes) if harness
           else make(params, nc, mazes, learners, lanes))
    # the ports are the signature's signals (an always-ready stream's ready is a constant)
    ports = [Value.cast(v) for _, _, v in top.signature.flatten(top)]
    ports = [v for v in ports if isinstance(v, Signal)]
    return verilog.convert(top, name="top" if harness else name, ports=ports, emit_src=False,
                           strip_internal_attrs=True)
