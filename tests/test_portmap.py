"""The port map and the instantiation template (flow.portmap, written by flow.generate),
checked against the generated Verilog's own module header, against widths and offsets
worked out here from the parameters and model.trace.FIELDS, against the layouts' own
packing, and by compiling the template with the core."""

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from amaranth.back import verilog
from amaranth.hdl import Const, Module, signed, unsigned
from amaranth.lib import data, enum, wiring
from amaranth.lib.wiring import In, Out

from eda.verilator import verilator_bin, verilator_env
from flow.generate import WAIVERS, build, main
from flow.portmap import (FORMAT_VERSION, instance_template, port_map, port_map_json,
                          project_version, verilog_ports)
from hdl.core.learner_core import ErrorCode, burst_cycles, obs_layout, trace_layout
from hdl.core.qtable import row_layout
from model.output import write_atomic
from model.maze import ACTIONS
from model.params import Params
from model.trace import FIELDS

# (id, params, lookahead, trace)
CONFIGS = [
    ("default", Params(), False, True),
    ("small-lookahead", Params(rows=3, cols=7, rp_slots=5, q_width=12, q_frac=9), True, True),
    ("no-trace", Params(rows=4, cols=4, rp_slots=3, rate_window=5), False, False),
    ("one-slot-lookahead-no-trace", Params(rows=2, cols=2, rp_slots=1), True, False),
]
LINTED = tuple(name for name, *_ in CONFIGS)

_cache = {}


def generated(config_id):
    """The outputs of one configuration, made once per test session (a Yosys run each)."""
    if config_id not in _cache:
        _, p, lookahead, trace = next(c for c in CONFIGS if c[0] == config_id)
        _cache[config_id] = build(p, lookahead=lookahead, trace=trace)
    return _cache[config_id]


def config(config_id):
    return next(c for c in CONFIGS if c[0] == config_id)[1:]


def header_ports(text, module="learner_core"):
    """The module's ports as the Verilog declares them: {name: (direction, width, signed)}.
    Parsed here, apart from flow.portmap's own reader."""
    head = re.search(r"^module " + module + r"\((.*?)\);", text, re.S | re.M)
    assert head, "no module header"
    names = [n.strip() for n in head.group(1).split(",")]
    body = text[head.end():text.index("endmodule", head.end())]
    out = {}
    for direction, sign, hi, lo, name in re.findall(
            r"^\s*(input|output)\s+(signed\s+)?(?:\[(-?\d+):(-?\d+)\]\s+)?(\w+);", body,
            re.M):
        if not hi:
            width = 1
        elif (hi, lo) == ("-1", "0"):
            width = 0           # Yosys's zero-width port
        else:
            width = int(hi) - int(lo) + 1
        out[name] = (direction, width, bool(sign))
    assert sorted(out) == sorted(names)
    return out


def expected_members(p, lookahead, trace):
    """Interface member -> width, from the hardware contract's port list."""
    members = {
        "obs.payload": p.state_bits + 2, "obs.valid": 1, "obs.ready": 1,
        "action.payload": 2, "action.valid": 1, "action.ready": 1,
        "learner": 2, "seed": 31, "error": 1, "error_code": 2, "idle": 1,
        "q_rb_addr": (p.n_states - 1).bit_length(), "q_rb_data": 4 * p.q_width,
        "rp_rb_addr": (p.n_states - 1).bit_length(), "rp_rb_data": 2 * p.rp_slots,
        "cursor": max(1, (p.rp_slots - 1).bit_length()),   # one bit at least
        "n_rps": p.rp_slots.bit_length(), "mode": 2,
    }
    if trace:
        members.update({"trace.payload": sum(f[1](p) for f in FIELDS if f[3]),
                        "trace.valid": 1, "trace.ready": 1})
    if lookahead:
        members.update({"preview": 4 * p.state_bits, "preview_end": 4})
    return members


def ports(pmap):
    return {q["name"]: q for q in pmap["ports"]}


def fields(port):
    return [(f["name"], f["offset"], f["width"], f["signed"]) for f in port["layout"]["fields"]]


@pytest.mark.parametrize("config_id", [c[0] for c in CONFIGS])
def test_map_matches_the_verilog_module_header(config_id):
    out = generated(config_id)
    verilog = header_ports(out.verilog)
    mapped = {q["name"]: (q["direction"], q["width"], q["signed"])
              for q in out.port_map["ports"]}
    assert mapped == verilog
    assert verilog_ports(out.verilog, "learner_core") == verilog     # the generator's reader
    # every port named as Amaranth flattens its member, and every member there
    p, lookahead, trace = config(config_id)
    members = {q["member"]: q["width"] for q in out.port_map["ports"] if q["member"]}
    assert members == expected_members(p, lookahead, trace)
    for q in out.port_map["ports"]:
        if q["member"]:
            assert q["name"] == q["member"].replace(".", "__")
    assert ("preview" in verilog) == lookahead and ("trace__payload" in verilog) == trace
    assert {q["direction"] for q in out.port_map["ports"] if q["member"] in
            ("obs.payload", "obs.valid", "action.ready", "learner", "seed")} == {"input"}
    assert ports(out.port_map)["obs__ready"]["direction"] == "output"


@pytest.mark.parametrize("config_id", [c[0] for c in CONFIGS])
def test_clock_reset_and_metadata(config_id):
    out = generated(config_id)
    pmap = out.port_map
    p, lookahead, trace = config(config_id)
    by_name = ports(pmap)
    assert by_name["clk"]["role"] == "clock" and by_name["rst"]["role"] == "reset"
    assert pmap["clock"] == {"port": "clk", "edge": "rising", "domain": "sync"}
    assert pmap["reset"] == {"port": "rst", "active": "high", "synchronous": True,
                             "domain": "sync"}
    assert pmap["format_version"] == FORMAT_VERSION and pmap["module"] == "learner_core"
    assert pmap["options"] == {"lookahead": lookahead, "trace": trace}
    params = {k: v for k, v in p.to_dict().items() if not k.startswith("mmrl_")}
    assert pmap["params"] == params and Params.from_dict(pmap["params"]) == p
    assert pmap["generator"]["version"] == project_version()
    # the Verilog's header names the same parameters and options
    first = out.verilog.splitlines()[0]
    assert all(f"{k}={v!r}" in first for k, v in params.items()) and "mmrl" not in first
    assert f"lookahead={lookahead!r}, trace={trace!r}" in first
    assert json.loads(port_map_json(pmap)) == pmap
    streams = {i["member"]: i for i in pmap["interfaces"]}
    assert streams["obs"]["flow"] == "in" and streams["action"]["flow"] == "out"
    assert streams["obs"]["signature"] == "amaranth.lib.stream.Signature"
    assert set(streams["obs"]["ports"]) == {"obs__payload", "obs__valid", "obs__ready"}
    assert ("trace" in streams) == trace


@pytest.mark.parametrize("config_id", [c[0] for c in CONFIGS])
def test_the_action_encoding_and_the_interface_timing(config_id):
    pmap = generated(config_id).port_map
    p, lookahead, _ = config(config_id)
    action = ports(pmap)["action__payload"]
    assert action["enum"] == {"name": "Action",
                              "members": {"UP": 0, "DOWN": 1, "LEFT": 2, "RIGHT": 3}}
    # the moves the world makes of them: up is a row up, right a column right
    assert [ACTIONS[v] for v in action["enum"]["members"].values()] == \
        [(-1, 0), (1, 0), (0, -1), (0, 1)]
    timing = pmap["timing"]
    assert timing["clear_clocks"] == p.n_states
    assert timing["trace_buffer_records"] == 2
    assert timing["burst_clocks"] == burst_cycles(p, lookahead)
    assert "Action: 0 UP, 1 DOWN, 2 LEFT, 3 RIGHT" in generated(config_id).template


def test_project_version_is_the_installed_one():
    import importlib.metadata
    assert project_version() == importlib.metadata.version("rp-robot-brain")


@pytest.mark.parametrize("config_id", [c[0] for c in CONFIGS])
def test_field_offsets(config_id):
    out = generated(config_id)
    p, lookahead, trace = config(config_id)
    by_name = ports(out.port_map)
    sb = p.state_bits
    assert fields(by_name["obs__payload"]) == [("state", 0, sb, False),
                                               ("reward", sb, 1, False),
                                               ("end", sb + 1, 1, False)]
    if trace:
        expected, offset = [], 0
        for name, width, is_signed, core, _ in FIELDS:
            if core:
                expected.append((name, offset, width(p), is_signed))
                offset += width(p)
        assert fields(by_name["trace__payload"]) == expected
        assert by_name["trace__payload"]["width"] == offset
    assert fields(by_name["q_rb_data"]) == [(f"[{i}]", i * p.q_width, p.q_width, True)
                                            for i in range(4)]
    assert fields(by_name["rp_rb_data"]) == [(f"[{i}]", 2 * i, 2, False)
                                             for i in range(p.rp_slots)]
    assert [f["path"] for f in by_name["rp_rb_data"]["layout"]["fields"]] == \
        [[i] for i in range(p.rp_slots)]
    if lookahead:
        assert fields(by_name["preview"]) == [(f"[{i}]", i * sb, sb, False) for i in range(4)]
        assert by_name["preview"]["layout"]["kind"] == "array"
    assert by_name["error_code"]["enum"] == {"name": "ErrorCode", "members": {
        "NONE": 0, "STATE": 1, "LEARNER": 2, "SEED": 3}}
    assert {m.name: m.value for m in ErrorCode} == by_name["error_code"]["enum"]["members"]
    for q in out.port_map["ports"]:       # no overlaps, no gaps, within the port
        if "layout" in q:
            spans = [(f["offset"], f["width"]) for f in q["layout"]["fields"]]
            assert [o for o, _ in spans] == [sum(w for _, w in spans[:i])
                                            for i in range(len(spans))]
            assert sum(w for _, w in spans) == q["width"]


def pack(port, values):
    """A word packed by the map's offsets from {field name: value}."""
    word = 0
    for f in port["layout"]["fields"]:
        word |= (values[f["name"]] & ((1 << f["width"]) - 1)) << f["offset"]
    return word


def unpack(port, word):
    out = {}
    for f in port["layout"]["fields"]:
        v = word >> f["offset"] & ((1 << f["width"]) - 1)
        if f["signed"] and v >> (f["width"] - 1):
            v -= 1 << f["width"]
        out[f["name"]] = v
    return out


def const_bits(layout, init):
    return Const.cast(layout.const(init)).value


@pytest.mark.parametrize("config_id", ["default", "small-lookahead"])
def test_layout_packing_equals_packing_by_the_map(config_id):
    out = generated(config_id)
    p, _, _ = config(config_id)
    by_name = ports(out.port_map)
    record = {"step": 0xDEADBEEF, "state": p.n_states - 1, "reward": 1, "end": 0, "action": 2,
              "r_count": 1, "mode": 2, "cursor": p.rp_slots - 2, "n_rps": p.rp_slots,
              "q_write": 1, "q_state": 3, "q_action": 3,
              "q_value": -(1 << p.q_frac) // 3, "events": 0b1010010}
    port = by_name["trace__payload"]
    word = const_bits(trace_layout(p), record)
    assert word == pack(port, record)
    assert unpack(port, word) == record
    obs = {"state": p.n_states - 2, "reward": 0, "end": 1}
    assert const_bits(obs_layout(p), obs) == pack(by_name["obs__payload"], obs)
    row = [-(1 << (p.q_width - 1)), 5, (1 << (p.q_width - 1)) - 1, -1]
    assert const_bits(row_layout(p), row) == \
        pack(by_name["q_rb_data"], {f"[{i}]": v for i, v in enumerate(row)})
    assert unpack(by_name["q_rb_data"], const_bits(row_layout(p), row)) == \
        {f"[{i}]": v for i, v in enumerate(row)}


def compile_template(tmp_path, out):
    (tmp_path / "learner_core.v").write_text(out.verilog)
    (tmp_path / "learner_core_inst.v").write_text(out.template)
    (tmp_path / "top.v").write_text(
        "module top;\n" + out.template + "endmodule\n")
    # the core's waivers for the core's file only: the template is held to -Wall
    waivers = re.sub(r"^(lint_off -rule \w+)$", r'\1 -file "*learner_core.v"',
                     Path(WAIVERS).read_text(), flags=re.M)
    assert waivers.count('-file "*learner_core.v"') == waivers.count("lint_off")
    (tmp_path / "core.vlt").write_text(waivers)
    env = verilator_env()
    # the wrapper drives no input and reads no output
    r = subprocess.run([verilator_bin(env), "--lint-only", "-Wall", "-Wno-UNDRIVEN",
                        "-Wno-UNUSEDSIGNAL", "--top-module", "top",
                        "core.vlt", "learner_core.v", "top.v"],
                       cwd=tmp_path, env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "%Warning" not in r.stderr and "%Error" not in r.stderr, r.stderr
    if shutil.which("iverilog"):
        r = subprocess.run(["iverilog", "-o", os.devnull, "-s", "top", "learner_core.v",
                            "top.v"], cwd=tmp_path, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr + r.stdout


@pytest.mark.parametrize("config_id", LINTED)
def test_instance_template_compiles_with_the_core(tmp_path, config_id):
    out = generated(config_id)
    compile_template(tmp_path, out)
    # one wire per port, of its width, connected by name, with a comment
    by_name = ports(out.port_map)
    decls = re.findall(r"^wire (?:\[(\d+):0\] )?(\w+);", out.template, re.M)
    assert {n: int(w) + 1 if w else 1 for w, n in decls} == \
        {n: q["width"] for n, q in by_name.items()}
    conns = re.findall(r"^\s*\.(\w+)\((\w+)\),?$", out.template, re.M)
    assert [a for a, b in conns] == [b for a, b in conns] == list(by_name)
    sb = config(config_id)[0].state_bits
    line = next(x for x in out.template.splitlines() if x.startswith("wire [")
                and " obs__payload;" in x)
    assert line.endswith(f"// input, obs.payload: [{sb - 1}:0] state, [{sb}] reward, "
                         f"[{sb + 1}] end")
    assert "// output, error_code: ErrorCode: 0 NONE, 1 STATE, 2 LEARNER, 3 SEED" \
        in out.template


@pytest.mark.parametrize("old, new", [
    ("wire [30:0] seed;", "wire [29:0] seed;"),     # a wire of the wrong width
    ("  .seed(seed),\n", ""),                        # a port left unconnected
])
def test_the_compile_check_catches_a_broken_template(tmp_path, old, new):
    out = generated("default")
    assert old in out.template
    with pytest.raises(AssertionError):
        compile_template(tmp_path, out._replace(template=out.template.replace(old, new)))


def test_generate_writes_all_three_from_the_same_options(tmp_path, capsys):
    args = ["--out", str(tmp_path), "--lookahead", "--no-trace", "--set", "rows=3",
            "--set", "cols=7", "--set", "rp_slots=5"]
    assert main(args) == 0
    files = sorted(os.listdir(tmp_path))
    assert files == ["learner_core.ports.json", "learner_core.v", "learner_core_inst.v"]
    pmap = json.loads((tmp_path / "learner_core.ports.json").read_text())
    verilog = (tmp_path / "learner_core.v").read_text()
    assert pmap["options"] == {"lookahead": True, "trace": False}
    assert pmap["params"]["cols"] == 7 and pmap["params"]["rp_slots"] == 5
    assert pmap["generator"]["command"] == ("python -m flow.generate --set rows=3 --set cols=7 "
                                            "--set rp_slots=5 --lookahead --no-trace")
    assert {q["name"]: (q["direction"], q["width"], q["signed"]) for q in pmap["ports"]} == \
        header_ports(verilog)
    assert "preview" in header_ports(verilog)
    assert "trace__payload" not in header_ports(verilog)
    assert (tmp_path / "learner_core_inst.v").read_text().count(".preview(preview)") == 1
    assert capsys.readouterr().out.count("wrote ") == 3


@pytest.mark.parametrize("setting, words", [
    ("gamma=1.0", "gamma=1.0: must be in [0, 1)"),
    ("rp_slots=0", "rp_slots=0: the core needs at least one RP slot"),
    ("rows=abc", "rows='abc': not a valid int"),
    ("nonsense", "'nonsense': expected NAME=VALUE"),
])
def test_bad_set_is_one_clear_line_and_writes_nothing(tmp_path, capsys, setting, words):
    out = tmp_path / "out"
    assert main(["--out", str(out), "--lookahead", "--set", setting]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and words in err and err.count("\n") == 1, err
    assert not out.exists()


def test_write_atomic_keeps_the_old_file_on_failure(tmp_path, monkeypatch):
    path = tmp_path / "x.v"
    write_atomic(path, "old\n")
    assert path.read_text() == "old\n"
    assert oct(path.stat().st_mode & 0o777) == oct(0o666 & ~_umask())

    def fail(src, dst):
        raise OSError("disk full")
    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        write_atomic(path, "new\n")
    assert path.read_text() == "old\n"
    assert os.listdir(tmp_path) == ["x.v"]


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


class Colour(enum.Enum, shape=3):
    RED = 6
    GREEN = 1


class Nested(wiring.Component):
    """Shapes the core does not have: a struct of an array of structs with an enum leaf, a
    member with a dimension, a plain sub-interface and a signed port."""

    def __init__(self):
        cell = data.StructLayout({"flag": 1, "colour": Colour})
        self.layout = data.StructLayout({
            "head": unsigned(2), "cells": data.ArrayLayout(cell, 2), "tail": signed(5)})
        super().__init__({
            "bus": In(wiring.Signature({"word": Out(self.layout), "strobe": In(1)})),
            "taps": Out(4).array(2),
            "level": In(signed(6)),
        })

    def elaborate(self, platform):
        m = Module()
        m.d.sync += [self.taps[0].eq(self.level), self.taps[1].eq(self.bus.word.as_value())]
        m.d.comb += self.bus.strobe.eq(self.level[0])
        return m


def test_nested_layouts_dimensions_and_enums():
    toy = Nested()
    pmap = port_map(toy, name="nested", params=Params(), options={})
    text = verilog.convert(toy, name="nested", emit_src=False)
    assert {q["name"]: (q["direction"], q["width"], q["signed"]) for q in pmap["ports"]} == \
        header_ports(text, "nested") == verilog_ports(text, "nested")
    by_name = ports(pmap)
    assert by_name["taps__1"]["member"] == "taps[1]"
    assert by_name["bus__word"]["direction"] == "input"       # Out inside an In interface
    assert by_name["bus__strobe"]["direction"] == "output"
    assert by_name["level"]["signed"] is True
    assert fields(by_name["bus__word"]) == [
        ("head", 0, 2, False),
        ("cells[0].flag", 2, 1, False), ("cells[0].colour", 3, 3, False),
        ("cells[1].flag", 6, 1, False), ("cells[1].colour", 7, 3, False),
        ("tail", 10, 5, True)]
    leaf = by_name["bus__word"]["layout"]["fields"][2]
    assert leaf["path"] == ["cells", 0, "colour"]
    assert leaf["enum"] == {"name": "Colour", "members": {"RED": 6, "GREEN": 1}}
    record = {"head": 3, "cells": [{"flag": 1, "colour": Colour.RED},
                                   {"flag": 0, "colour": Colour.GREEN}], "tail": -7}
    flat = {"head": 3, "cells[0].flag": 1, "cells[0].colour": 6, "cells[1].flag": 0,
            "cells[1].colour": 1, "tail": -7}
    assert const_bits(toy.layout, record) == pack(by_name["bus__word"], flat)
    assert unpack(by_name["bus__word"], const_bits(toy.layout, record)) == flat
    assert "(6 RED, 1 GREEN)" in instance_template(pmap)
