"""The LSI flow's DRC repair (flow.asic.drc_repair, flow.asic.def_routes): the routed DEF's
wires as rectangles, the nets at an error box, magic's error listing, taking nets' wiring out
of a DEF and putting another's in; where the tools are installed, a layout given an error
repaired by rerouting the net."""

import subprocess

import pytest

from flow.asic import def_routes, drc_repair, reports, tools

# qrouter's DEF of the LFSR, cut to two nets and two special nets (DEF units: 100 a um)
DEF = """VERSION 5.6 ;
UNITS DISTANCE MICRONS 100 ;
NETS 2 ;
- _48_
  ( NOR2X1_2 Y ) 
  ( BUFX4_5 A ) 
+ ROUTED metal1 ( 9760 6600 ) ( 9680 * ) M2_M1 
  NEW metal2 ( 9680 6600 ) ( * 5400 ) M3_M2 
  NEW metal3 ( 9680 5400 ) ( 9200 * ) ;
- draw
  ( PIN draw ) 
  ( NAND3X1_9 A ) 
+ ROUTED metal2 ( 100 100 ) ( * 900 ) ;
END NETS

SPECIALNETS 2 ;
- clk_bF$buf4
;
- draw
+ ROUTED metal1 40 ( 1265 7700 ) ( 1330 * ) ;
END SPECIALNETS
END DESIGN
"""

# what magic printed for the drc listing script on a layout with one isolated via pad
LISTING = """drc-count 1
drc-units 0.10000000149011612
drc-error {Metal2 area < 20 (Mosis #+++)} -22 -22 -18 -18
drc-error {Metal3 area < 20 (Mosis #+++)} -22 -22 -18 -18
"""


def test_routed_wires_and_vias_are_rectangles():
    shapes = def_routes.net_shapes(DEF)
    assert set(shapes) == {"_48_", "draw"}
    got = [(l, *(round(v, 3) for v in r)) for l, *r in shapes["_48_"]]
    assert got == [
        # 0.3 um wide, reaching 0.15 um past its ends; a via's pads are 0.4 um squares
        ("metal1", 96.65, 65.85, 97.75, 66.15),
        ("metal1", 96.6, 65.8, 97.0, 66.2), ("metal2", 96.6, 65.8, 97.0, 66.2),
        ("metal2", 96.65, 53.85, 96.95, 66.15),
        ("metal2", 96.6, 53.8, 97.0, 54.2), ("metal3", 96.6, 53.8, 97.0, 54.2),
        ("metal3", 91.85, 53.85, 96.95, 54.15)]
    # a special net's wire has its own width and ends where it says
    special = def_routes.net_shapes(DEF, special=True)
    assert [(l, *(round(v, 3) for v in r)) for l, *r in special["draw"]] == [
        ("metal1", 12.65, 76.8, 13.3, 77.2)]
    assert def_routes.via_layers("M3_M2") == ("metal2", "metal3")
    assert def_routes.via_layers("viagen21_post") == ("metal1", "metal2")
    assert def_routes.via_layers("FILL") is None


def test_the_nets_near_a_box_on_its_layers():
    shapes = def_routes.net_shapes(DEF)
    box = (97.1, 60.0, 97.2, 60.1)          # 0.15 um right of _48_'s metal2 wire
    assert def_routes.nets_near(shapes, {"metal2"}, box, 0.3) == ["_48_"]
    assert def_routes.nets_near(shapes, {"metal2"}, box, 0.1) == []
    assert def_routes.nets_near(shapes, {"metal1"}, box, 0.3) == []
    assert def_routes.nets_near(shapes, set(), (0.5, 0.5, 0.6, 0.6), 0.3) == ["draw"]


def test_magics_listing_is_read_in_um_and_its_rules_name_layers():
    count, errors = drc_repair.parse_drc_listing(LISTING)
    assert count == 1
    assert errors == [("Metal2 area < 20 (Mosis #+++)", (-2.2, -2.2, -1.8, -1.8)),
                      ("Metal3 area < 20 (Mosis #+++)", (-2.2, -2.2, -1.8, -1.8))]
    assert drc_repair.error_layers("Metal1 spacing < 3 (Mosis #7.2)") == {"metal1"}
    assert drc_repair.error_layers("Via2 spacing < 3") == {"metal2", "metal3"}
    assert drc_repair.error_layers("Via spacing < 3") == {"metal1", "metal2"}
    assert drc_repair.error_layers("N-Well spacing < 18") == set()
    with pytest.raises(tools.FlowError, match="no error count"):
        drc_repair.parse_drc_listing("magic: Can't find cell lfsr\n")


def test_a_nets_wiring_comes_out_and_another_dEFs_goes_in():
    bare = def_routes.without_wiring(DEF, ["draw"])
    assert def_routes.net_shapes(bare).keys() == {"_48_"}
    assert "( NAND3X1_9 A )" in bare and "SPECIALNETS 1 ;" in bare
    assert "NETS 2 ;" in bare and "- clk_bF$buf4" in bare
    # the rerouted DEF moved _48_'s wire too (as qrouter does to what it read): only the
    # named net's wiring is taken from it
    other = DEF.replace("( 100 100 ) ( * 900 )", "( 100 100 ) ( 500 * )").replace(
        "( 9680 5400 ) ( 9200 * )", "( 9680 5400 ) ( 9300 * )")
    other = other.replace("+ ROUTED metal1 40 ( 1265 7700 ) ( 1330 * ) ;",
                          "+ ROUTED metal1 40 ( 1000 7700 ) ( 1330 * ) ;")
    merged = def_routes.replace_nets(DEF, other, ["draw"])
    assert "( 100 100 ) ( 500 * )" in merged and "( 9680 5400 ) ( 9200 * )" in merged
    assert "( 1000 7700 )" in merged and "SPECIALNETS 2 ;" in merged
    assert def_routes.replace_nets(DEF, DEF, ["draw"]) == DEF


def test_the_rerouted_nets_rc_lines_replace_theirs_only():
    rc = "a 1 X/Y 1 ( 1.0 0.1 B/A )\nb 1 X/Z 1 ( 2.0 0.2 C/A )\n"
    other = "a 1 X/Y 1 ( 9.0 0.9 B/A )\nb 1 X/Z 1 ( 8.0 0.8 C/A )\n"
    assert drc_repair.replace_rc_lines(rc, other, ["b"]) == (
        "a 1 X/Y 1 ( 1.0 0.1 B/A )\nb 1 X/Z 1 ( 8.0 0.8 C/A )\n")
    with pytest.raises(tools.FlowError, match="no RC line for net c"):
        drc_repair.replace_rc_lines(rc, other, ["c"])


def test_a_pad_under_the_minimum_area_keeps_the_vias_off_its_spot():
    errors = [("Metal3 area < 20 (Mosis #+++)", (2065.4, 1481.8, 2065.8, 1482.2)),
              ("Metal1 area < 20 (Mosis #+++)", (10.0, 20.0, 10.4, 20.4)),
              ("Metal2 spacing < 3 (Mosis #9.2)", (1.0, 1.0, 1.2, 1.2)),
              ("Metal6 area < 40", (5.0, 5.0, 5.4, 5.4))]
    assert drc_repair.small_pad_obstructions(errors, halo=0.3) == [
        (4.7, 4.7, 5.7, 5.7, "metal5"),          # no metal7, and metal1 has no metal0
        (9.7, 19.7, 10.7, 20.7, "metal2"),
        (2065.1, 1481.5, 2066.1, 1482.5, "metal2"),
        (2065.1, 1481.5, 2066.1, 1482.5, "metal4")]
    script = drc_repair.reroute_script("via stack 1\nread_def t.def\n", "in.def", ["a"],
                                       "o.def", "o.rc", [(1, 2, 3.5, 4, "metal4")])
    lines = script.splitlines()
    assert lines.index("obstruction 1 2 3.5 4 metal4") < lines.index("read_def in.def")


def test_the_reroute_script_routes_the_nets_around_the_others():
    cfg = "verbose 1\nread_lef x.lef\nvia stack 1\nread_def top.def\n" \
          "qrouter::standard_route top_route.def false true\nquit\n"
    script = drc_repair.reroute_script(cfg, "in.def", ["a", "b$buf"], "out.def", "out.rc")
    lines = script.splitlines()
    assert lines[:4] == ["verbose 1", "read_lef x.lef", "via stack 1", "read_def in.def"]
    assert "foreach n [list {a} {b$buf}] { stage1 route $n }" in lines
    assert lines[-3:] == ["write_def out.def", "write_delays out.rc", "quit"]
    assert not any("standard_route" in line for line in lines)
    with pytest.raises(tools.FlowError, match="no read_def"):
        drc_repair.reroute_script("verbose 1\n", "in.def", ["a"], "o.def", "o.rc")


@pytest.mark.skipif(not tools.tools_present(), reason="Debian's qflow, qflow-tech-osu018 "
                    "and opensta are not installed (make asic installs them)")
def test_an_error_put_into_a_routed_layout_is_rerouted_away(tmp_path):
    """The LFSR routed clean, then one net given an isolated via pad (under metal2's and
    metal3's minimum area) outside the cells: the repair finds that net alone, reroutes it,
    and the layout is DRC-clean and matches the netlist (LVS)."""
    pytest.importorskip("klayout", reason="KLayout draws the layout (make asic installs it)")
    from flow.asic.run import run
    entry = run("lfsr", tmp_path, progress=lambda line: None)
    folder = tmp_path / "lfsr"
    assert entry["drc_errors"] == 0 and entry["drc_repair"]["rounds"] == []
    routed = (folder / "lfsr.def").read_text()
    net = sorted(def_routes.net_shapes(routed))[0]
    head, sep, rest = routed.partition(f"\n- {net}\n")
    end = rest.index(";")
    (folder / "lfsr.def").write_text(head + sep + rest[:end]
                                     + "\n  NEW metal2 ( -200 -200 ) M3_M2 " + rest[end:])
    said = []
    record = drc_repair.repair(folder, "lfsr", progress=said.append)
    assert record["errors_before"] >= 1 and record["errors_after"] == 0
    assert record["rounds"][0]["nets"] == [net]
    assert record["rounds"][0]["outcome"] == "rerouted"
    assert any("rerouting 1 nets" in line for line in said)
    assert "( -200 -200 )" not in (folder / "lfsr.def").read_text()
    for stage in ("migrate", "drc"):
        subprocess.run(["qflow", "-T", "osu018", stage, "lfsr"], cwd=folder,
                       capture_output=True, check=True)
    assert reports.drc_errors((folder / "log" / "drc.log").read_text()) == 0
    lvs = subprocess.run(["qflow", "-T", "osu018", "lvs", "lfsr"], cwd=folder,
                         capture_output=True, text=True)
    assert "Circuits match uniquely" in (folder / "log" / "lvs.log").read_text(), lvs.stdout
