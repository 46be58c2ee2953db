"""Waveforms people can read (sim.waves): the wrapper's named trace fields, a dump of its level
only, the window, the GTKWave save file; short runs on the builds cached in build/sim, on
Icarus, and on Verilator in the long tier (its build with waves takes a minute or two)."""

import os
import subprocess
from pathlib import Path

import pytest

from flow import generate
from hdl.core.interface import trace_layout
from model import Params
from sim import fst, waves
from sim.__main__ import main as sim_main
from sim.config import CosimConfig
from sim.runner import cosimulate

P = Params()
STEPS = 300
WINDOW = (100, 150)


def test_the_wrapper_slices_each_trace_field_where_the_layout_puts_it():
    out = generate.build(P)
    text = waves.wrapper_verilog(out.verilog, out.port_map, "icarus")
    for name, f in trace_layout(P):
        kind = "signed " if f.shape.signed else ""
        bits = f"[{f.width - 1}:0] " if f.width > 1 else ""
        assert (f"wire {kind}{bits}trace_{name} = "
                f"trace__payload[{f.offset + f.width - 1}:{f.offset}];") in text
    assert "$dumpvars(1, learner_core_waves)" in text       # the wrapper's level only
    assert "$dumpvars(0, learner_core_waves)" in waves.wrapper_verilog(
        out.verilog, out.port_map, "icarus", everything=True)


@pytest.mark.parametrize("text, part", [
    ("150:100", "--wave-steps 150:100: the last step comes before the first"),
    ("a:b", "--wave-steps a:b: must be FIRST:LAST, two step numbers"),
    ("100", "must be FIRST:LAST"),
    ("100:300", "--wave-steps 100:300: must be steps of the run, 0 to 299"),
])
def test_a_bad_window_is_one_error_line(text, part, tmp_path, capsys):
    code = sim_main(["--sim", "icarus", "--steps", str(STEPS), "--wave-steps", text,
                     "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error: ") and part in err[0], err


def test_make_sim_passes_the_window():
    p = subprocess.run(["make", "-n", "-s", "sim", "WAVE_STEPS=10:20"], capture_output=True,
                       text=True, cwd=Path(__file__).resolve().parent.parent,
                       env={**os.environ, "SIM": ""})
    assert p.returncode == 0 and "--wave-steps 10:20" in p.stdout.splitlines()[-1], p.stderr


def test_the_lz4_reader_copies_overlapping_matches():
    # "abc", then 9 bytes from 3 back (the match overlaps what it copies), then "x"
    block = bytes([0x35]) + b"abc" + bytes([3, 0]) + bytes([0x10]) + b"x"
    assert fst._lz4_block(block, 13) == b"abcabcabcabcx"


@pytest.fixture(scope="module", params=["icarus", pytest.param("verilator",
                                                                 marks=pytest.mark.long)])
def runs(request, tmp_path_factory):
    """Runs of the same configuration on a simulator: the whole run and a window."""
    out = {}
    for name, kw in (("full", {}), ("window", {"wave_steps": WINDOW})):
        folder = tmp_path_factory.mktemp(f"{request.param}-{name}")
        cfg = CosimConfig(nc=100, seed=3, steps=STEPS, out_dir=str(folder))
        summary = cosimulate(cfg, request.param, waves=True, root="build/sim", **kw)
        assert summary["mismatches"] == 0 and summary["steps"] == STEPS
        assert summary["waves"] == str(folder / "waves.fst")
        out[name] = folder
    return out


def test_the_dump_holds_the_wrappers_level_with_the_named_fields(runs):
    names = fst.fst_signals(runs["full"] / "waves.fst")
    top = waves.TOP
    for field, f in trace_layout(P):
        assert f"{top}.trace_{field}" + (f"[{f.width - 1}:0]" if f.width > 1 else "") in names
    for port in ("obs__valid", "action__ready", "trace__payload[90:0]", "mode[1:0]"):
        assert f"{top}.{port}" in names
    # the wrapper's level (and, from Verilator, the ports again in $rootio): no net of the
    # core's instance
    assert {n.split(".")[0] for n in names} <= {top, "$rootio"}
    assert all(n.count(".") == 1 for n in names)
    assert len([n for n in names if n.startswith(top)]) < 50


def test_the_save_file_names_signals_of_the_dump(runs):
    names = set(fst.fst_signals(runs["full"] / "waves.fst"))
    lines = (runs["full"] / "waves.gtkw").read_text().splitlines()
    shown = [line for line in lines if line and line[0] not in "[@-*"]
    assert set(shown) <= names, set(shown) - names
    wanted = ["obs__valid", "obs__ready", "obs__payload", "action__valid", "action__ready",
              "action__payload", "trace__valid", "trace__ready", "trace__payload", "mode",
              "cursor", "n_rps", *(f"trace_{field}" for field, _ in trace_layout(P))]
    bare = {name.split(".")[1].split("[")[0] for name in shown}
    assert set(wanted) <= bare


def test_a_window_starts_later_ends_sooner_and_is_smaller(runs):
    full, part = (runs[k] / "waves.fst" for k in ("full", "window"))
    (t0, t1), (w0, w1) = fst.fst_span(full), fst.fst_span(part)
    assert t0 == 0 and t0 < w0 < w1 < t1
    # about 50 of 300 steps, at about one step a clock (10 ns)
    assert 40 * 10e-9 < w1 - w0 < 80 * 10e-9
    assert part.stat().st_size < full.stat().st_size / 2


def test_the_save_file_opens_on_the_first_few_hundred_clocks_of_its_dump(runs):
    """The view starts where the dump does (later for a window) and its zoom puts about
    SHOWN_CLOCKS clocks of 10 ns in the window's wave area (GTKWave: 2 ** -zoom time units
    in 200 pixels), in a window of WINDOW_SIZE."""
    for kind in ("full", "window"):
        start, _, exponent = fst.fst_header(runs[kind] / "waves.fst")
        lines = (runs[kind] / "waves.gtkw").read_text().splitlines()
        assert f"[timestart] {start}" in lines
        assert "[size] {} {}".format(*waves.WINDOW_SIZE) in lines
        (zoom,) = [float(line[1:].split()[0]) for line in lines if line.startswith("*")]
        area = waves.WINDOW_SIZE[0] - waves.SIGNALS_WIDTH - 20
        clocks = 2 ** -zoom / 200 * area * 10.0 ** exponent / 10e-9
        assert 200 <= clocks <= 500 and abs(clocks - waves.SHOWN_CLOCKS) < 1
    assert fst.fst_header(runs["window"] / "waves.fst")[0] > 0
