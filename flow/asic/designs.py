"""What the LSI flow builds: the designs, their parameters and their Verilog, with the
names made plain for qflow's tools.

Amaranth names a struct field as an escaped identifier (``\\trace__payload.end``); Yosys
writes it into the BLIF as the net ``trace__payload.end``, which qflow's tools read as BLIF's
``.end`` keyword, so the netlist they write stops there, silently. :func:`plain_names`
renames every escaped identifier to a plain one before synthesis (``trace__payload_end``), so
the design's own names survive into the netlist and its timing reports.
"""

import re
from dataclasses import dataclass

from flow import generate
from flow.portmap import verilog_ports
from model.params import Params, ParamError

__all__ = ["Design", "DESIGNS", "plain_names", "design_params", "design_verilog"]


@dataclass(frozen=True)
class Design:
    """One design of the flow.

    Parameters
    ----------
    top : str
        The Verilog module.
    overrides : dict
        The parameters it is built with, over :class:`model.params.Params`'s defaults.
    gate_level : bool
        Whether the cosimulation's testbench drives it (the core's ports), so its
        netlists are simulated against the golden model.
    about : str
        One line for the summary and the docs.
    density : float
        The placement's initial density (:class:`flow.asic.project.PlaceOptions`) when the
        command line gives none: what the router has room to finish on.
    seed : int
        graywolf's random seed when the command line gives none.
    """
    top: str
    overrides: dict
    gate_level: bool
    about: str
    density: float = 0.6
    seed: int = 12345


#: The paper-sized core (16-bit Q values, two RP slots: what the paper's 150 words hold),
#: the default core (24-bit Q, eight slots) and the closed loop (the default core and the
#: hardware maze world).
DESIGNS = {
    "core-small": Design("learner_core",
                         {"q_width": 16, "q_frac": 14, "rounding": "floor", "rp_slots": 2},
                         True, "the paper-sized core: Q in 16 bits (14 fraction), 2 RP slots, "
                               "TD step rounded down",
                         # at 0.5 qrouter left 1,719 of 22,183 nets after its first stage,
                         # at 0.35 811 and its second stage took hours; at 0.28 514, and
                         # the second stage routed them all in 7 minutes. Seed 3: 1 DRC
                         # error (a pin's pad), which the repair removes, LVS matching
                         # (seeds 12345, 2, 4: 5, 8, 4 errors before the repair)
                         density=0.28, seed=3),
    "core": Design("learner_core", {}, True,
                   "the default core: Q in 24 bits (22 fraction), 8 RP slots"),
    "closed-loop": Design("closed_loop", {}, False,
                          "the default core closed with the hardware maze world"),
    "lfsr": Design("lfsr", {}, False,
                   "the core's random source alone: a small design to try the flow on "
                   "(a few minutes)"),
}

_KEYWORDS = frozenset("""always and assign automatic begin buf bufif0 bufif1 case casex casez
cell cmos config deassign default defparam design disable edge else end endcase endconfig
endfunction endgenerate endmodule endprimitive endspecify endtable endtask event for force
forever fork function generate genvar highz0 highz1 if ifnone incdir include initial inout
input instance integer join large liblist library localparam macromodule medium module nand
negedge nmos nor noshowcancelled not notif0 notif1 or output parameter pmos posedge primitive
pull0 pull1 pulldown pullup pulsestyle_ondetect pulsestyle_onevent rcmos real realtime reg
release repeat rnmos rpmos rtran rtranif0 rtranif1 scalared showcancelled signed small
specify specparam strong0 strong1 supply0 supply1 table task time tran tranif0 tranif1 tri
tri0 tri1 triand trior trireg unsigned use uwire vectored wait wand weak0 weak1 while wire
wor xnor xor""".split())
_ESCAPED = re.compile(r"\\(\S+)(\s)")
_PLAIN = re.compile(r"(?<![\\\w$])[A-Za-z_][A-Za-z0-9_$]*")


def plain_names(text):
    """``text`` (Verilog) with every escaped identifier renamed to a plain one: each
    character other than a letter, digit or ``_`` becomes ``_``, a name that would start
    with a digit or be a keyword gets ``n_`` before it, and a name already taken gets a
    number after it. The same escaped name always gets the same plain one."""
    taken = set(_PLAIN.findall(text))
    renamed = {}

    def plain(mo):
        name = mo.group(1)
        if name not in renamed:
            new = re.sub(r"[^A-Za-z0-9_]", "_", name)
            if not re.match(r"[A-Za-z_]", new) or new in _KEYWORDS:
                new = "n_" + new
            base, i = new, 1
            while new in taken:
                new, i = f"{base}_{i}", i + 1
            taken.add(new)
            renamed[name] = new
        return renamed[name] + mo.group(2)
    return _ESCAPED.sub(plain, text)


def design_params(design, assignments=()):
    """The parameters of ``design`` with ``NAME=VALUE`` ``assignments`` over them."""
    if design not in DESIGNS:
        raise ParamError(f"design {design!r}: must be one of {', '.join(DESIGNS)}")
    extra = dict(Params.parse_assignment(a) for a in assignments)
    return Params().replace(**{**DESIGNS[design].overrides, **extra})


def design_verilog(design, params):
    """The Verilog of ``design`` for ``params``, with plain names, and its ports
    (``{name: (direction, width, signed)}``, read off the text)."""
    spec = DESIGNS[design]
    if spec.top == "learner_core":
        text = generate.build(params, spec.top).verilog
    elif spec.top == "lfsr":
        from amaranth.back import verilog
        from hdl.core.lfsr import Lfsr
        text = verilog.convert(Lfsr(params), name="lfsr", emit_src=False,
                               strip_internal_attrs=True)
    else:
        from flow.synth_harness import check_design, design_verilog as loop_verilog
        check_design("closed_loop", params)
        text = loop_verilog("closed_loop", params, harness=False)
    text = plain_names(text)
    return text, verilog_ports(text, spec.top)
