"""The plain-Verilog testbenches, the FuseSoC simulation target's (of the AXI4-Stream wrapper)
and one of the bare core: each replays a run of the golden model and checks every action and
every trace record bit for bit, with the streams paused at random (no cocotb, no Python at
run time).

The golden model's run gives, step by step, the observation, the action and the trace
record (:func:`golden_run`); they go into three ``$readmemh`` files. The environment is the
model's world, so the observations are the ones the core's actions lead to only if the
core is right: the testbench offers them in order and checks each action as it comes.
"""

import re

from hdl.core.controller import LEARNER_CODES
from hdl.core.interface import obs_layout, trace_layout
from model.learner import Learner
from model.lfsr import seed_state
from model.trace import CORE_FIELDS, FIELD_NAMES
from model.world import World

from .axis import RESET_SYNC_STAGES, axis_ports

__all__ = ["golden_run", "hex_lines", "testbench"]

#: Clocks with no trace record after which the testbench fails (the longest burst is
#: 2 n_states + 6 clocks; the pauses add a few).
TIMEOUT_MARGIN = 200


def _pack(layout, values):
    word = 0
    for name, field in layout:
        word |= (values[name] & ((1 << field.width) - 1)) << field.offset
    return word


def golden_run(params, learner="rp", nc=1000, seed=0, steps=2000):
    """The model's run: three lists of integers, the observation, action and trace
    record payloads of each step (the core's layouts, lowest bit first)."""
    world = World(nc, seed, params.trial_limit)
    model = Learner(params, learner, "fixed", seed, trace=True)
    olay, tlay = obs_layout(params), trace_layout(params)
    obs_words, actions, records = [], [], []
    obs = world.observe()
    for t in range(steps):
        state, reward, end = obs
        obs_words.append(_pack(olay, {"state": state, "reward": int(reward),
                                      "end": int(bool(end))}))
        action = model.step(*obs)
        actions.append(action)
        record = dict(zip(FIELD_NAMES, model.records[t]))
        records.append(_pack(tlay, {name: record[name] for name in CORE_FIELDS}))
        obs = world.step(action)
    return obs_words, actions, records


def hex_lines(words, width):
    """``$readmemh`` text: one word a line, ``width`` bits."""
    digits = -(-width // 4)
    return "".join(f"{w:0{digits}x}\n" for w in words)


#: The bare core's names for the wrapper's ports the testbench drives and reads.
BARE_NAMES = {"aclk": "clk", "s_axis_obs_tdata": "obs__payload",
              "s_axis_obs_tvalid": "obs__valid", "s_axis_obs_tready": "obs__ready",
              "m_axis_action_tdata": "action__payload", "m_axis_action_tvalid": "action__valid",
              "m_axis_action_tready": "action__ready", "m_axis_trace_tdata": "trace__payload",
              "m_axis_trace_tvalid": "trace__valid", "m_axis_trace_tready": "trace__ready"}


def testbench(pmap, params, learner, seed, steps, name="learner_core_axis",
              files=("obs.hex", "action.hex", "trace.hex"), bare=False):
    """The testbench's Verilog text (module ``NAME_tb``) for a run of ``steps`` steps of
    ``learner`` with the model's ``seed``, reading the words from ``files``. With ``bare``
    it is the core's own (module ``pmap["module"]``, ``rst`` active high, the payloads
    unpadded: the words' padding is 0, so they compare zero-extended)."""
    ports = axis_ports(pmap)
    width = {p["name"]: p["width"] for p in ports}
    timeout = 2 * params.n_states + TIMEOUT_MARGIN
    if "m_axis_trace_tdata" not in width:
        raise ValueError("the testbench checks the trace: build the core with its trace")
    ow, aw, tw = (width[f"{b}_tdata"] for b in ("s_axis_obs", "m_axis_action",
                                                "m_axis_trace"))
    if bare:
        name = pmap["module"]
        ports = [{"name": p["name"], "direction": p["direction"], "width": p["width"]}
                 for p in pmap["ports"]]
        names = dict(BARE_NAMES)
        reset = {"reg": "rst = 1'b1", "release": "rst <= 1'b0", "running": "!rst",
                 "what": "the core"}
    else:
        names = {k: k for k in BARE_NAMES}
        reset = {"reg": "aresetn = 1'b0", "release": "aresetn <= 1'b1", "running": "aresetn",
                 "what": "the AXI4-Stream wrapper"}
    pwidth = {p["name"]: p["width"] for p in ports}
    driven = {names["aclk"], "rst", "aresetn", names["s_axis_obs_tdata"],
              names["s_axis_obs_tvalid"], names["m_axis_action_tready"],
              names["m_axis_trace_tready"], "learner", "seed"}
    decl = []
    for p in ports:
        rng = f"[{p['width'] - 1}:0] " if p["width"] != 1 else ""
        if p["name"] in driven:
            continue
        kind = "reg" if p["direction"] == "input" else "wire"
        init = " = 0" if kind == "reg" else ""
        decl.append(f"    {kind} {rng}{p['name']}{init};")
    conns = ",\n".join(f"        .{p['name']}({p['name']})" for p in ports)
    text = f"""// {name}_tb: a testbench of {reset['what']}, generated by flow.ip (the FuseSoC
// simulation target's is the wrapper's). It replays {steps} steps of the golden model's run
// (learner {learner}, seed {seed}) on {name} and checks every action and trace record bit
// for bit (the padding too), with every stream paused at random; it prints PASS or FAIL and
// a reason. No timescale: the core's files have none (Icarus's default, 1 s, for all).
`default_nettype none
module {name}_tb;
    localparam integer STEPS = {steps};
    localparam integer TIMEOUT = {timeout};
    reg aclk = 1'b0;
    always #5 aclk = ~aclk;
    reg {reset['reg']};
    reg [1:0] learner = 2'd{LEARNER_CODES[learner]};
    reg [30:0] seed = 31'h{seed_state(seed):x};
    reg [{pwidth[names['s_axis_obs_tdata']] - 1}:0] s_axis_obs_tdata = 0;
    reg s_axis_obs_tvalid = 1'b0;
    reg m_axis_action_tready = 1'b0;
    reg m_axis_trace_tready = 1'b0;
{chr(10).join(decl)}
    reg [{ow - 1}:0] obs_words [0:STEPS - 1];
    reg [{aw - 1}:0] action_words [0:STEPS - 1];
    reg [{tw - 1}:0] trace_words [0:STEPS - 1];

    {name} dut (
{conns}
    );

    integer offered = 0, actions = 0, records = 0, quiet = 0;
    reg [31:0] draw = 32'h2545f491;     // xorshift: the pauses
    initial begin
        $readmemh("{files[0]}", obs_words);
        $readmemh("{files[1]}", action_words);
        $readmemh("{files[2]}", trace_words);
        repeat (5) @(posedge aclk);
        {reset['release']};
    end

    task fail(input [8*48-1:0] what, input integer step);
        begin
            $display("FAIL: step %0d: %0s", step, what);
            $finish;
        end
    endtask

    always @(posedge aclk) begin
        draw = draw ^ (draw << 13);
        draw = draw ^ (draw >> 17);
        draw = draw ^ (draw << 5);
        if ({reset['running']}) begin
            if (error) fail("error raised", records);
            // the observations in order, each held until taken, some held back a clock
            if (s_axis_obs_tvalid && s_axis_obs_tready) offered = offered + 1;
            if (!s_axis_obs_tvalid || s_axis_obs_tready) begin
                s_axis_obs_tvalid <= offered < STEPS && draw[1:0] != 2'b00;
                s_axis_obs_tdata <= offered < STEPS ? obs_words[offered] : 0;
            end
            if (m_axis_action_tvalid && m_axis_action_tready) begin
                if (m_axis_action_tdata !== action_words[actions]) begin
                    $display("action %h, model %h", m_axis_action_tdata, action_words[actions]);
                    fail("the action differs from the model's", actions);
                end
                actions = actions + 1;
            end
            quiet = quiet + 1;
            if (m_axis_trace_tvalid && m_axis_trace_tready) begin
                if (m_axis_trace_tdata !== trace_words[records]) begin
                    $display("record %h, model %h", m_axis_trace_tdata, trace_words[records]);
                    fail("the trace record differs from the model's", records);
                end
                records = records + 1;
                quiet = 0;
                if (records == STEPS) begin
                    $display("PASS: %0d steps, every action and trace record bit-exact with the golden model", STEPS);
                    $finish;
                end
            end
            if (quiet > TIMEOUT) fail("no trace record for TIMEOUT clocks", records);
            m_axis_action_tready <= draw[3:2] != 2'b00;
            m_axis_trace_tready <= draw[5:4] != 2'b00;
        end
    end
endmodule
`default_nettype wire
"""
    if bare:
        # the wrapper's names, in the body, become the core's (longest first)
        for old in sorted(BARE_NAMES, key=len, reverse=True):
            text = re.sub(rf"\b{old}\b", BARE_NAMES[old], text)
    return text


# the reset's length in the testbench (5 clocks) is longer than the synchroniser's
assert RESET_SYNC_STAGES < 5
