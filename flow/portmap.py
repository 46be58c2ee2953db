"""The learner core's port map and its Verilog instantiation template.

Both are read off the component itself, never from a list kept by hand: the ports are the
members of ``core.signature`` flattened exactly as Amaranth's Verilog back end flattens them
(:meth:`amaranth.lib.wiring.Signature.flatten`, the path joined with ``__``), plus the clock
and the reset of Amaranth's default ``sync`` domain. A port whose shape is an
``amaranth.lib.data`` layout lists its fields (bit offsets from the lowest bit, widths,
signedness, nested layouts and arrays to their leaves); a port whose shape is an enumeration
lists its members.

:func:`port_map` gives a JSON-ready ``dict``, :func:`port_map_json` its text and
:func:`instance_template` a Verilog instance of the module with every port on a wire of its
own name. :func:`verilog_ports` reads the port list back off a generated module header (the
generator checks the map against it).
"""

import enum as py_enum
import json
import re

import amaranth
from amaranth.hdl import ClockDomain, Shape
from amaranth.lib import data, wiring

from model.output import PACKAGE, project_version

__all__ = ["FORMAT", "FORMAT_VERSION", "core_params", "project_version", "port_map",
           "port_map_json", "instance_template", "verilog_ports"]

#: What the port map file is, and the version of its layout (bumped on any change to the
#: keys a reader relies on).
FORMAT = "rp-robot-brain/port-map"
FORMAT_VERSION = 1



def core_params(params):
    """The parameters the core is made from: every field of ``params`` but the ``mmrl_*``
    ones, which belong to the software baseline."""
    return {k: v for k, v in params.to_dict().items() if not k.startswith("mmrl_")}


def _member_name(path):
    """``('obs', 'payload')`` -> ``'obs.payload'``; an array index as ``[i]``."""
    out = ""
    for key in path:
        out += f"[{key}]" if isinstance(key, int) else (f".{key}" if out else str(key))
    return out


def _enum_of(shape):
    if isinstance(shape, type) and issubclass(shape, py_enum.Enum):
        return {"name": shape.__qualname__,
                "members": {m.name: m.value for m in shape}}
    return None


def _fields(layout, base=0, path=()):
    """The leaves of ``layout``, lowest bit first: name (relative to the port, ``a.b[2]``),
    path, bit offset, width, signedness, and the enumeration of an enum-shaped leaf."""
    out = []
    for key, field in sorted(layout, key=lambda item: item[1].offset):
        sub = (*path, key)
        offset = base + field.offset
        if isinstance(field.shape, data.Layout):
            out += _fields(field.shape, offset, sub)
            continue
        shape = Shape.cast(field.shape)
        name = "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in sub).lstrip(".")
        leaf = {"name": name, "path": list(sub), "offset": offset, "width": shape.width,
                "signed": shape.signed}
        kind = _enum_of(field.shape)
        if kind:
            leaf["enum"] = kind
        out.append(leaf)
    return out


def _layout_kind(layout):
    for cls, kind in ((data.StructLayout, "struct"), (data.UnionLayout, "union"),
                      (data.ArrayLayout, "array"), (data.FlexibleLayout, "flexible")):
        if isinstance(layout, cls):
            return kind
    return type(layout).__name__


def _port(name, direction, shape, member, role=None):
    cast = Shape.cast(shape)
    port = {"name": name, "direction": direction, "width": cast.width, "signed": cast.signed,
            "member": member}
    if role:
        port["role"] = role
    if isinstance(shape, data.Layout):
        port["layout"] = {"kind": _layout_kind(shape), "fields": _fields(shape)}
    kind = _enum_of(shape)
    if kind:
        port["enum"] = kind
    return port


def port_map(core, *, name="learner_core", params=None, options=None, command=None,
             encodings=None, timing=None):
    """The port map of ``core`` (a :class:`amaranth.lib.wiring.Component`) as a
    JSON-ready ``dict``.

    ``params`` (a :class:`model.params.Params`), ``options`` (the constructor's keyword
    options) and ``command`` (the command that regenerates the files) go into the metadata;
    by default they are read off a :class:`hdl.core.learner_core.LearnerCore`.
    ``encodings`` gives ports of a plain shape the enumeration of their values
    (``{port: (name, {member: value})}``); ``timing``, a dict, goes in as it is.
    """
    if params is None:
        params = core.params
    if options is None:
        options = {"lookahead": bool(core.lookahead), "trace": bool(core.has_trace)}
    sync = ClockDomain("sync")    # the domain the core's logic is clocked by
    ports = [
        _port(sync.clk.name, "input", 1, None, role="clock"),
        _port(sync.rst.name, "input", 1, None, role="reset"),
    ]
    for path, member, _value in core.signature.flatten(core):
        direction = "input" if member.flow == wiring.In else "output"
        ports.append(_port("__".join(map(str, path)), direction, member.shape,
                           _member_name(path)))
    for port in ports:
        if port["name"] in (encodings or {}):
            kind, members = encodings[port["name"]]
            port["enum"] = {"name": kind, "members": dict(members)}
    interfaces = []
    for path, member in core.signature.members.flatten():
        if member.is_signature and len(path) == 1:
            cls = type(member.signature.flip() if member.flow == wiring.In
                       else member.signature)
            interfaces.append({
                "member": path[0],
                "flow": "in" if member.flow == wiring.In else "out",
                "signature": f"{cls.__module__}.{cls.__qualname__}",
                "ports": [p["name"] for p in ports
                          if p["member"] and p["member"].startswith(path[0] + ".")],
            })
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "module": name,
        "generator": {"command": command, "project": PACKAGE,
                      "version": project_version(), "amaranth": amaranth.__version__},
        "params": core_params(params),
        "options": dict(options),
        "clock": {"port": sync.clk.name, "edge": "rising" if sync.clk_edge == "pos"
                  else "falling", "domain": sync.name},
        "reset": {"port": sync.rst.name, "active": "high",
                  "synchronous": not sync.async_reset, "domain": sync.name},
        "interfaces": interfaces,
        "ports": ports,
        **({"timing": dict(timing)} if timing is not None else {}),
    }


def port_map_json(pmap):
    """The map's text: indented JSON, keys in the order written, one final newline."""
    return json.dumps(pmap, indent=2) + "\n"


def _range(width, offset=0):
    """``[hi:lo]``, ``[lo]`` for one bit; a zero-width port as Yosys declares it,
    ``[-1:0]``."""
    hi = offset + width - 1
    return f"[{offset}]" if width == 1 else f"[{hi}:{offset}]"


def _describe(port, pmap):
    """The comment of one port: direction, member, and the fields or enum members."""
    if port.get("role") == "clock":
        text = f"input, clock ({pmap['clock']['edge']} edge)"
    elif port.get("role") == "reset":
        reset = pmap["reset"]
        text = (f"input, reset (active {reset['active']}, "
                f"{'synchronous' if reset['synchronous'] else 'asynchronous'})")
    else:
        text = f"{port['direction']}, {port['member']}"
        if port["signed"]:
            text += " (signed)"
        if port["width"] == 0:
            text += ", zero width (no bits; Yosys declares it [-1:0])"
    if "layout" in port:
        parts = []
        for f in port["layout"]["fields"]:
            label = port["member"] + f["name"] if f["name"].startswith("[") else f["name"]
            part = f"{_range(f['width'], f['offset'])} {label}"
            if f["signed"]:
                part += " signed"
            if "enum" in f:
                part += " (" + ", ".join(f"{v} {k}" for k, v in f["enum"]["members"].items()) + ")"
            parts.append(part)
        text += f": {', '.join(parts)}"
    if "enum" in port:
        members = ", ".join(f"{v} {k}" for k, v in port["enum"]["members"].items())
        text += f": {port['enum']['name']}: {members}"
    return text


def instance_template(pmap, instance=None):
    """Verilog text: one wire per port, of the port's name and width, and an instance of
    the module with every port connected by name to its wire. Meant to be pasted into (or
    ``include``d in) the body of the module that uses the core."""
    name = pmap["module"]
    instance = instance or f"{name}_inst"
    ports = pmap["ports"]
    decl = [f"wire {_range(p['width']) + ' ' if p['width'] != 1 else ''}{p['name']};"
            for p in ports]
    pad = max(map(len, decl))
    fields = ", ".join(f"{k}={v!r}" for k, v in pmap["params"].items())
    options = ", ".join(f"{k}={v!r}" for k, v in pmap["options"].items())
    lines = [
        f"// {name}: instantiation template, generated by flow.generate with the port map",
        f"// {name}.ports.json, from Params({fields}), options {options}.",
        "// Every port is on a wire of its own name; paste into the module that uses the",
        "// core and drive the inputs. Fields are given lowest bit first.",
        "",
    ]
    lines += [f"{d.ljust(pad)}  // {_describe(p, pmap)}" for d, p in zip(decl, ports)]
    lines += ["", f"{name} {instance} ("]
    conns = [f"  .{p['name']}({p['name']})" for p in ports]
    lines += [c + ("," if i < len(conns) - 1 else "") for i, c in enumerate(conns)]
    lines += [");", ""]
    return "\n".join(lines)


_HEADER = re.compile(r"^module\s+(\S+?)\s*\((.*?)\);", re.S | re.M)
_DECL = re.compile(r"^\s*(input|output|inout)\s+(?:wire\s+|reg\s+)?(signed\s+)?"
                   r"(?:\[(-?\d+):(-?\d+)\]\s+)?([A-Za-z_][A-Za-z0-9_$]*)\s*;", re.M)


def verilog_ports(text, module):
    """The ports of ``module`` in Verilog ``text`` (Yosys's output style: the port names in
    the header, one declaration per port in the body): ``{name: (direction, width,
    signed)}`` in the header's order. A port Yosys declares ``[-1:0]`` is Amaranth's
    zero-width port (width 0)."""
    for m in _HEADER.finditer(text):
        if m.group(1).lstrip("\\") != module:
            continue
        names = [n.strip() for n in m.group(2).split(",") if n.strip()]
        end = text.find("endmodule", m.end())
        body = text[m.end():end if end >= 0 else len(text)]
        decls = {}
        for d in _DECL.finditer(body):
            hi, lo = d.group(3), d.group(4)
            if hi is None:
                width = 1
            elif (int(hi), int(lo)) == (-1, 0):
                width = 0   # Yosys's zero-width port
            else:
                width = abs(int(hi) - int(lo)) + 1
            decls[d.group(5)] = (d.group(1), width, bool(d.group(2)))
        missing = [n for n in names if n not in decls]
        if missing:
            raise ValueError(f"module {module}: no declaration for port(s) "
                             f"{', '.join(missing)}")
        return {n: decls[n] for n in names}
    raise ValueError(f"no module {module} in the Verilog text")
