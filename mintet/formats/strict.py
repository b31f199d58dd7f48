"""Strict checks of the ASCII point data that meshio parses loosely, run before meshio reads a file.

meshio reads the numbers of ASCII VTK, VTU, Gmsh and XDMF files with
numpy's text parsing, which takes "1e" as 1 and reads coordinates as one
stream, so that a node line with an extra value shifts every point after
it.  Each check below finds the point block of its format, requires every
token in it to be a decimal literal, their number to be exactly three per
point (per line where the format has lines), and raises Malformed
otherwise.  A binary Gmsh file is checked only for what meshio would
allocate before reading it (the counts a section announces, and node tags:
meshio makes an array as long as the largest tag, ASCII or binary) and
for parametric node blocks, which meshio refuses without saying where.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from itertools import islice

from .text import Malformed, is_number

__all__ = ["check_ascii"]


# numpy's text parsing (meshio's) reads about 120 characters of a number and stops
# there without a word: "1" and 400 zeros read as 1e119.  No writer needs more than
# ~25 characters for a double, so a longer literal is refused rather than misread.
LONGEST_NUMBER = 100


def _numbers(tokens: list[str], what: str) -> None:
    for t in tokens:
        if not is_number(t):
            raise Malformed(f"{what}: {t[:40]!r} is not a number")
        if len(t) > LONGEST_NUMBER:
            raise Malformed(f"{what}: a number of {len(t)} characters ({t[:12]}...), longer than the "
                            f"{LONGEST_NUMBER} that are read exactly")


def _count(tok: str, what: str) -> int:
    if not tok.isdigit():
        raise Malformed(f"{what}: expected a count, got {tok[:40]!r}")
    return int(tok)


def _vtk(data: bytes) -> None:
    lines = data.split(b"\n", 4)
    if len(lines) < 4 or lines[2].strip().upper() != b"ASCII":
        return
    text = data.decode("ascii", errors="replace")
    toks = text.split()
    try:
        k = toks.index("POINTS")
    except ValueError:
        return  # meshio says what is missing
    n = _count(toks[k + 1] if k + 1 < len(toks) else "", "POINTS")
    block = toks[k + 3: k + 3 + 3 * n]
    if len(block) < 3 * n:
        raise Malformed(f"POINTS announces {n} points, the file ends after {len(block)} numbers (truncated?)")
    _numbers(block, "POINTS")
    after = toks[k + 3 + 3 * n: k + 4 + 3 * n]
    if after and is_number(after[0]):
        raise Malformed(f"POINTS announces {n} points but more numbers follow them")


def _gmsh_binary_counts(data: bytes, head: list[str]) -> None:
    """Refuse a binary Gmsh file whose node or element counts cannot fit in it.

    meshio allocates what a section announces before reading it, so a garbled
    count would cost gigabytes of zeros; a node takes 24 bytes or more (three
    doubles), an element or a block at least one.
    """
    for section, per in ((b"$Nodes\n", 24), (b"$Elements\n", 1)):
        at = data.find(section)
        if at < 0:
            continue
        at += len(section)
        if head[0].startswith("2"):  # the count is an ASCII line, the records binary
            line = data[at:data.find(b"\n", at)].split()
            counts = [int(line[0])] if len(line) == 1 and line[0].isdigit() else []
        else:  # 4.x: blocks, count, min tag, max tag as size_t
            size = 4 if head[2] == "4" else 8
            raw = data[at:at + 2 * size]
            counts = ([int.from_bytes(raw[i:i + size], "little") for i in (0, size)]
                      if len(raw) == 2 * size else [])
        for c in counts:
            if c * per > len(data):
                name = section.decode().strip()
                raise Malformed(f"{name} announces {c} entries, more than a {len(data)}-byte file can hold")
        if section == b"$Nodes\n" and head[0].startswith("4.1"):
            _gmsh41_node_tags(data, at, 4 if head[2] == "4" else 8)
        elif section == b"$Nodes\n" and head[0].startswith("4"):
            _gmsh40_node_tags(data, at)


# meshio allocates an integer for every node tag up to the largest (Gmsh 2.2 ASCII, 4.0 and
# 4.1): a garbled tag would cost gigabytes (and minutes).  2**27 tags (1 GB) is far more than
# any mesh this tool takes.
_MAX_NODE_TAG = 2**27


# meshio refuses them (as it reads the block); the message says so in words.
_PARAMETRIC = "$Nodes: a block of parametric nodes (meshio does not read them)"


def _tag_bound(top: int) -> None:
    if top > _MAX_NODE_TAG:
        raise Malformed(f"$Nodes holds a node tag of {top}, above the {_MAX_NODE_TAG} this reader takes (garbled?)")


def _ascii_tag(tok: str) -> None:
    """A node tag of an ASCII Gmsh file: a whole number from 1 to _MAX_NODE_TAG (meshio reads 2.2's as a float)."""
    if not tok.isdigit() or int(tok) < 1:
        raise Malformed(f"$Nodes: a node tag must be a whole number from 1, got {tok[:40]!r}")
    _tag_bound(int(tok))


def _gmsh40_node_tags(data: bytes, at: int) -> None:
    """The same bound on a binary Gmsh 4.0 file: blocks of (int tag, three doubles) records, counts as 8-byte longs."""
    def word(p: int, width: int) -> int:
        return int.from_bytes(data[p:p + width], "little", signed=width == 4)

    blocks, p, top = word(at, 8), at + 16, 0
    for _ in range(min(blocks, len(data))):
        if p + 20 > len(data):
            break
        k = min(word(p + 12, 8), (len(data) - p - 20) // 28)  # meshio reads what the file holds of a block
        p += 20
        top = max([top] + [word(p + i * 28, 4) for i in range(k)])
        p += k * 28
    _tag_bound(top)


def _gmsh41_node_tags(data: bytes, at: int, size: int) -> None:
    """Refuse a binary Gmsh 4.1 file with a node tag above _MAX_NODE_TAG (its $Nodes at ``at``).

    A block is 'dimension entity parametric' (ints) and a count, then the tags and three doubles a node.
    """
    def word(p: int, width: int) -> int:
        return int.from_bytes(data[p:p + width], "little")

    if at + 4 * size > len(data):
        return
    blocks, tags, p = word(at, size), [word(at + 3 * size, size)], at + 4 * size  # the max tag announced
    for _ in range(min(blocks, len(data))):
        if p + 12 + size > len(data):
            break
        if word(p + 8, 4):
            raise Malformed(_PARAMETRIC)
        k = word(p + 12, size)
        p += 12 + size
        if k * size > len(data) - p:
            break  # a count the file cannot hold: meshio refuses it
        tags.extend(word(p + i * size, size) for i in range(k))
        p += k * (size + 24)
    _tag_bound(max(tags))


def _gmsh(data: bytes) -> None:
    text = data.decode("ascii", errors="replace")
    lines = [line.split() for line in text.splitlines()]
    try:
        fmt = lines.index(["$MeshFormat"])
        start = lines.index(["$Nodes"])
        end = lines.index(["$EndNodes"])
    except ValueError:
        return
    head = lines[fmt + 1] if fmt + 1 < len(lines) else []
    if len(head) >= 3 and head[1] == "1":
        _gmsh_binary_counts(data, head)
        return
    if len(head) < 2 or head[1] != "0" or not (start < end):
        return  # a layout meshio will refuse
    body = lines[start + 1:end]
    if head[0].startswith("2"):
        count = body[0] if body else []
        n = _count(count[0] if len(count) == 1 else " ".join(count), "$Nodes")
        rows = body[1:]
        if len(rows) != n or any(len(r) != 4 for r in rows):
            raise Malformed(f"$Nodes announces {n} nodes of 'tag x y z', the section has other lines")
        for r in rows:
            _ascii_tag(r[0])
            _numbers(r[1:], "$Nodes")
        return
    if not head[0].startswith("4.1"):
        _gmsh40_ascii(body)
        return
    it = iter(body)
    header = next(it, [])
    if len(header) != 4:
        raise Malformed("$Nodes: expected 'blocks nodes min-tag max-tag'")
    for _ in range(_count(header[0], "$Nodes")):
        block = next(it, [])
        if len(block) != 4:
            raise Malformed("$Nodes: expected 'dimension entity parametric nodes' for an entity block")
        if block[2] != "0":
            raise Malformed(_PARAMETRIC)
        m = _count(block[3], "$Nodes")
        tags, coords = list(islice(it, m)), list(islice(it, m))  # a garbled count stops at the section's end
        if len(coords) < m or any(len(t) != 1 for t in tags) or any(len(c) != 3 for c in coords):
            raise Malformed(f"$Nodes: a block of {m} nodes needs {m} tag lines and {m} lines of 3 coordinates")
        for t in tags:
            _ascii_tag(t[0])
        for c in coords:
            _numbers(c, "$Nodes")
    if next(it, None) is not None:
        raise Malformed("$Nodes: lines after the last node block")


def _gmsh40_ascii(body: list[list[str]]) -> None:
    """Gmsh 4.0: 'blocks nodes', then per block 'entity dimension parametric nodes' and a 'tag x y z' line a node."""
    it = iter(body)
    header = next(it, [])
    if len(header) != 2:
        raise Malformed("$Nodes: expected 'blocks nodes' (Gmsh 4.0)")
    for _ in range(_count(header[0], "$Nodes")):
        block = next(it, [])
        if len(block) != 4:
            raise Malformed("$Nodes: expected 'entity dimension parametric nodes' for an entity block")
        for _ in range(_count(block[3], "$Nodes")):
            row = next(it, None)
            if row is None or len(row) != 4:
                raise Malformed(f"$Nodes: a block of {block[3]} nodes needs {block[3]} lines of 'tag x y z'")
            _ascii_tag(row[0])
            _numbers(row[1:], "$Nodes")
    if next(it, None) is not None:
        raise Malformed("$Nodes: lines after the last node block")


def _xml_points(path: str, find, what: str) -> None:
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, UnicodeDecodeError, ValueError) as e:
        raise Malformed(f"not well-formed XML ({' '.join(str(e).split())[:80]})") from None
    hit = find(root)
    if hit is None:
        return
    item, n = hit
    toks = (item.text or "").split()
    _numbers(toks, what)
    if n is not None and len(toks) != 3 * n:
        raise Malformed(f"{what}: {len(toks)} numbers for {n} points")


def _vtu(root):
    piece = root.find("./UnstructuredGrid/Piece")
    item = root.find("./UnstructuredGrid/Piece/Points/DataArray")
    if piece is None or item is None or item.get("format") != "ascii":
        return None
    n = piece.get("NumberOfPoints", "")
    return item, int(n) if n.isdigit() else None


def _xdmf(root):
    item = root.find(".//Geometry/DataItem")
    if item is None or item.get("Format", "XML") != "XML":
        return None
    dims = (item.get("Dimensions") or "").split()
    return item, int(dims[0]) if len(dims) == 2 and dims[0].isdigit() and dims[1] == "3" else None


def check_ascii(path: str, ext: str) -> None:
    """Raise Malformed unless the ASCII point block of the file (if it has one) is strictly numbers, 3 per point."""
    if ext in (".vtu", ".xdmf"):
        _xml_points(path, _vtu if ext == ".vtu" else _xdmf, "Points" if ext == ".vtu" else "Geometry")
        return
    with open(path, "rb") as fh:
        data = fh.read()
    (_vtk if ext == ".vtk" else _gmsh)(data)
