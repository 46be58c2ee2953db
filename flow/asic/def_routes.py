"""The routed wires of a DEF file as rectangles, and the nets that reach a place: what
the DRC repair (:mod:`.drc_repair`) needs to name the nets at magic's error boxes.

qrouter writes a net's wiring as ``+ ROUTED metal1 ( X Y ) ( X2 * ) M2_M1 NEW metal2 ...``:
a wire runs from point to point (``*`` repeats the coordinate before), a via name after a
point puts that via there. A regular wire is as wide as its layer and reaches half its width
past its end points; a special net's wire gives its width after the layer.
"""

import re

__all__ = ["WIRE_WIDTH", "VIA_HALF", "def_units", "net_shapes", "via_layers", "nets_near",
           "replace_nets", "without_wiring"]

#: Every routing layer's wire width in the OSU 0.18 um LEF (metal6's is 0.5 um), in um.
WIRE_WIDTH = {"metal6": 0.5}
#: Half the side of a via's square pads (M6_M5's are 0.25 um), in um: the LEF's vias.
VIA_HALF = {"M6_M5": 0.25}
_DEFAULT_WIDTH, _DEFAULT_HALF = 0.3, 0.2

_POINT = re.compile(r"\(\s*(\S+)\s+(\S+)(?:\s+\S+)?\s*\)")


def def_units(def_text):
    """The DEF file's database units per micron (``UNITS DISTANCE MICRONS N``)."""
    m = re.search(r"UNITS\s+DISTANCE\s+MICRONS\s+(\d+)", def_text)
    return int(m.group(1)) if m else 100


def via_layers(via):
    """The two metal layers a via joins, from its name (``M3_M2``: metal3 and metal2;
    qflow's ``viagenNM_post``: metalN and metalM), or None."""
    m = re.fullmatch(r"M(\d)_M(\d)", via) or re.fullmatch(r"viagen(\d)(\d)\w*", via)
    return (f"metal{m.group(2)}", f"metal{m.group(1)}") if m else None


def _wiring(block):
    """The wiring text of one net's block (``- NAME ... + ROUTED ...;``), or None."""
    routed = re.search(r"\+\s+(?:ROUTED|FIXED|COVER)\s+(.*?)(?:;\s*$|\Z)", block,
                       re.DOTALL | re.MULTILINE)
    return routed.group(1) if routed else None


def _wiring_shapes(wiring, units, special):
    """The rectangles ``(layer, x1, y1, x2, y2)`` in um of one net's wiring text."""
    shapes = []
    for piece in re.split(r"\bNEW\b", wiring):
        words = piece.split()
        if not words:
            continue
        layer = words[0]
        width = WIRE_WIDTH.get(layer, _DEFAULT_WIDTH)
        if special and len(words) > 1 and re.fullmatch(r"\d+", words[1]):
            width = int(words[1]) / units
        points, x, y = [], None, None
        for m in _POINT.finditer(piece):
            x = x if m.group(1) == "*" else int(m.group(1)) / units
            y = y if m.group(2) == "*" else int(m.group(2)) / units
            points.append((x, y))
        half = width / 2
        reach = 0.0 if special else half
        for (xa, ya), (xb, yb) in zip(points, points[1:]):
            shapes.append((layer, min(xa, xb) - (half if xa == xb else reach),
                           min(ya, yb) - (half if ya == yb else reach),
                           max(xa, xb) + (half if xa == xb else reach),
                           max(ya, yb) + (half if ya == yb else reach)))
        tail = piece[piece.rfind(")") + 1:].split() if ")" in piece else []
        joined = via_layers(tail[0]) if tail else None
        if joined and points:
            vx, vy = points[-1]
            h = VIA_HALF.get(tail[0], _DEFAULT_HALF)
            shapes += [(l, vx - h, vy - h, vx + h, vy + h) for l in joined]
    return shapes


def net_shapes(def_text, special=False):
    """``{net: [(layer, x1, y1, x2, y2), ...]}`` in um: the routed wires and via pads of
    every net of the DEF's NETS section (with ``special``, of its SPECIALNETS)."""
    units = def_units(def_text)
    found = _section_blocks(def_text, "SPECIALNETS" if special else "NETS")
    shapes = {}
    for name, block in found[1] if found else ():
        wiring = _wiring(block)
        if wiring is not None:
            shapes.setdefault(name, []).extend(_wiring_shapes(wiring, units, special))
    return shapes


def nets_near(shapes, layers, box, halo):
    """The nets with a shape on one of ``layers`` (all layers when empty) within ``halo``
    um of ``box`` ``(x1, y1, x2, y2)`` in um, sorted."""
    x1, y1, x2, y2 = box[0] - halo, box[1] - halo, box[2] + halo, box[3] + halo
    return sorted(net for net, rects in shapes.items()
                  if any((not layers or l in layers) and a < x2 and c > x1 and b < y2
                         and d > y1 for l, a, b, c, d in rects))


def _section_blocks(def_text, section):
    """``(head, [(net, block)], tail)`` of a NETS or SPECIALNETS section: the text before
    its first net, each net's text (``- NAME`` to its ``;``), the text from ``END``."""
    m = re.search(rf"^{section}\s+\d+\s*;\n(.*?)(?=^END {section}\b)", def_text,
                  re.DOTALL | re.MULTILINE)
    if not m:
        return None
    blocks = [(b.split()[1], b) for b in
              re.findall(r"^- \S+.*?;[ \t]*\n", m.group(1), re.DOTALL | re.MULTILINE)]
    return def_text[:m.start(1)], blocks, def_text[m.end(1):]


def _joined(section, head, blocks, tail):
    """A section's text again from :func:`_section_blocks`' parts (``blocks`` the nets'
    texts), its count line made to say how many."""
    head = re.sub(rf"^{section}\s+\d+\s*;", f"{section} {len(blocks)} ;", head,
                  flags=re.MULTILINE)
    return head + "".join(blocks) + tail


def replace_nets(def_text, other_text, nets):
    """``def_text`` with the wiring of ``nets`` (their NETS and SPECIALNETS entries) taken
    from ``other_text``, every other net's text kept as it was. (qrouter's DEF of a design
    it read routed moves other nets' off-grid pin taps onto the grid, so only the nets it
    routed itself are taken from it.)"""
    nets = set(nets)
    for section in ("NETS", "SPECIALNETS"):
        mine, theirs = _section_blocks(def_text, section), _section_blocks(other_text, section)
        if mine is None or theirs is None:
            continue
        head, blocks, tail = mine
        new = dict((n, b) for n, b in theirs[1] if n in nets)
        kept = [(n, new.pop(n, b)) for n, b in blocks if n not in nets or n in new]
        kept += sorted(new.items())
        def_text = _joined(section, head, [b for _, b in kept], tail)
    return def_text


def without_wiring(def_text, nets):
    """``def_text`` with the wiring of ``nets`` taken out: their NETS entries keep their
    pins only, their SPECIALNETS entries (qrouter's stubs to off-grid pins) go."""
    nets = set(nets)
    for section in ("NETS", "SPECIALNETS"):
        found = _section_blocks(def_text, section)
        if found is None:
            continue
        head, blocks, tail = found
        kept = []
        for n, b in blocks:
            if n not in nets:
                kept.append(b)
            elif section == "NETS":
                kept.append(re.sub(r"\s*\+\s*(?:ROUTED|FIXED|COVER)\b.*;", " ;", b,
                                   flags=re.DOTALL).rstrip() + "\n")
        def_text = _joined(section, head, kept, tail)
    return def_text
