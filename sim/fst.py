"""Reading an FST file (GTKWave's format, which both simulators write) as far as the
tests and the save file need: its header (the time span and unit, :func:`fst_header`,
:func:`fst_span`) and its signal names (:func:`fst_signals`, from the hierarchy block,
gzip or LZ4)."""

import zlib
from pathlib import Path

__all__ = ["fst_header", "fst_span", "fst_signals"]


def _fst_blocks(path):
    """The blocks of an FST file as ``(type, body)``."""
    data = Path(path).read_bytes()
    i = 0
    while i + 9 <= len(data):
        length = int.from_bytes(data[i + 1:i + 9], "big")
        yield data[i], data[i + 9:i + 1 + length]
        i += 1 + length


def fst_header(path):
    """``(start, end, exponent)`` from an FST file's header: the first and the last time it
    holds, in its unit, ``10 ** exponent`` seconds."""
    for kind, body in _fst_blocks(path):
        if kind == 0:                       # FST_BL_HDR
            start, end = (int.from_bytes(body[k:k + 8], "big") for k in (0, 8))
            return start, end, int.from_bytes(body[64:65], "big", signed=True)
    raise ValueError(f"{path}: no FST header")


def fst_span(path):
    """The first and the last time an FST file holds, in seconds (from its header)."""
    start, end, exponent = fst_header(path)
    return start * 10.0 ** exponent, end * 10.0 ** exponent


def _lz4_block(src, size):
    """An LZ4 block (the format, without a frame) decompressed to ``size`` bytes."""
    out = bytearray()
    i = 0
    while i < len(src):
        token = src[i]
        n, i = _lz4_length(src, i + 1, token >> 4)
        out += src[i:i + n]
        i += n
        if i >= len(src):
            break
        offset = src[i] | src[i + 1] << 8
        n, i = _lz4_length(src, i + 2, token & 15)
        for _ in range(n + 4):        # a match may overlap what it copies
            out.append(out[-offset])
    if len(out) != size:
        raise ValueError(f"LZ4 block: {len(out)} bytes, expected {size}")
    return bytes(out)


def _lz4_length(src, i, n):
    """A length from its token's 4 bits ``n`` and, when they are 15, the bytes from ``i``
    that add to it (each 255 but the last); returns the length and the next index."""
    if n == 15:
        while True:
            n += src[i]
            i += 1
            if src[i - 1] != 255:
                break
    return n, i


def _varint(data, i):
    value = shift = 0
    while True:
        b = data[i]
        i += 1
        value |= (b & 0x7F) << shift
        shift += 7
        if b < 0x80:
            return value, i


def _cstring(data, i):
    end = data.index(0, i)
    return data[i:end].decode(), end + 1


def fst_signals(path):
    """The signals an FST file declares, named as GTKWave names them: scopes joined by
    ``.``, a vector with its range and no space (``top.a[3:0]``; the writers put one before
    the range). In the file's order; reads the hierarchy block only (gzip or LZ4)."""
    hier = None
    for kind, body in _fst_blocks(path):
        size = int.from_bytes(body[:8], "big")
        if kind == 4:                       # FST_BL_HIER: gzip
            hier = zlib.decompress(body[8:], 16 + zlib.MAX_WBITS)
        elif kind == 6:                     # FST_BL_HIER_LZ4
            hier = _lz4_block(body[8:], size)
        elif kind == 7:                     # FST_BL_HIER_LZ4DUO: LZ4 twice
            once, j = _varint(body, 8)
            hier = _lz4_block(_lz4_block(body[j:], once), size)
    if hier is None:
        raise ValueError(f"{path}: no hierarchy block (not an FST file, or not closed)")
    names, scopes = [], []
    i = 0
    while i < len(hier):
        tag = hier[i]
        i += 1
        if tag == 254:                      # scope: type, name, component
            name, i = _cstring(hier, i + 1)
            _, i = _cstring(hier, i)
            scopes.append(name)
        elif tag == 255:                    # upscope
            scopes.pop()
        elif tag == 252:                    # attribute: type, subtype, name, argument
            _, i = _cstring(hier, i + 2)
            _, i = _varint(hier, i)
        elif tag == 253:                    # attribute end
            pass
        else:                               # a variable: type, direction, name, length, alias
            name, i = _cstring(hier, i + 1)
            _, i = _varint(hier, i)
            _, i = _varint(hier, i)
            names.append(".".join([*scopes, name.replace(" ", "")]))
    return names
