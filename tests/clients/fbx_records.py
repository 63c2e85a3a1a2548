"""Binary FBX records, read and written back as they were, for the client checks' own edits of
FBX files (fbx_pivots.py, fbx_time_stretch.py): the record tree (32-bit offsets below 7.5,
64-bit from it; every null record where the file had one), each record's properties decoded and
encoded again (arrays raw or zlib, as read), and the footer. A reader of the tests' own, not
keyfit's.
"""
import struct
import zlib

MAGIC = b"Kaydara FBX Binary  \0"
_SCALAR = {b"Y": "<h", b"C": "<B", b"I": "<i", b"F": "<f", b"D": "<d", b"L": "<q"}
_ARRAY = {b"f": "f", b"d": "d", b"l": "q", b"i": "i", b"b": "B"}


def _parse(data, at, wide):
    """The records from `at` to the null record that ends the list: (records, offset after)."""
    head = "<QQQ" if wide else "<III"
    size = struct.calcsize(head)
    out = []
    while True:
        end, count, length = struct.unpack_from(head, data, at)
        name_length = data[at + size]
        if end == 0:  # the null record
            return out, at + size + 1
        name = data[at + size + 1:at + size + 1 + name_length]
        props_at = at + size + 1 + name_length
        props = data[props_at:props_at + length]
        children, nested = [], props_at + length < end
        if nested:
            children, after = _parse(data, props_at + length, wide)
            assert after == end, (name, after, end)
        out.append({"name": name, "count": count, "props": props, "children": children,
                    "nested": nested})
        at = end


def _encode(records, start, wide):
    """The records' bytes, the list's null record included, written from offset `start`."""
    head = "<QQQ" if wide else "<III"
    size = struct.calcsize(head)
    out = bytearray()
    for r in records:
        at = start + len(out)
        body = bytes([len(r["name"])]) + r["name"] + r["props"]
        inner = b""
        if r["nested"]:
            inner = _encode(r["children"], at + size + len(body), wide)
        end = at + size + len(body) + len(inner)
        out += struct.pack(head, end, r["count"], len(r["props"])) + body + inner
    out += b"\0" * (size + 1)
    return bytes(out)


class File:
    """A binary FBX: `records` (the top-level list) to edit, then write()."""

    def __init__(self, path):
        data = open(path, "rb").read()
        assert data[:21] == MAGIC, f"{path}: not a binary FBX"
        (self.version,) = struct.unpack_from("<I", data, 23)
        self.wide = self.version >= 7500
        self.records, after = _parse(data, 27, self.wide)
        self.head = data[:27]
        self.footer = data[after:]

    def write(self, path):
        body = _encode(self.records, 27, self.wide)
        # The footer: its padding aligns what follows it to 16 bytes from the file's start.
        footer_id = self.footer[:16]
        rest = self.footer[16:]
        tail = rest[rest.index(struct.pack("<I", self.version), 4):] if len(rest) > 4 else rest
        out = bytearray(self.head) + body + footer_id + b"\0" * 4
        pad = (-len(out)) % 16
        out += b"\0" * (pad if pad else 16)
        out += tail
        open(path, "wb").write(bytes(out))


def walk(records):
    """Every record of the tree, depth first."""
    for r in records:
        yield r
        yield from walk(r["children"])


def child(record, name):
    return next((c for c in record["children"] if c["name"] == name), None)


def props(record):
    """The record's properties: a list of (type code, value), arrays as lists."""
    data, at, out = record["props"], 0, []
    while at < len(data):
        code = data[at:at + 1]
        at += 1
        if code in _SCALAR:
            (v,) = struct.unpack_from(_SCALAR[code], data, at)
            at += struct.calcsize(_SCALAR[code])
        elif code in _ARRAY:
            n, encoding, length = struct.unpack_from("<III", data, at)
            raw = data[at + 12:at + 12 + length]
            at += 12 + length
            v = list(struct.unpack(f"<{n}{_ARRAY[code]}", zlib.decompress(raw) if encoding else raw))
        elif code in (b"S", b"R"):
            (n,) = struct.unpack_from("<I", data, at)
            v = data[at + 4:at + 4 + n]
            at += 4 + n
        else:
            raise ValueError(f"property type {code!r} in {record['name']!r}")
        out.append((code, v))
    return out


def set_props(record, values):
    """Writes the (type code, value) list back as the record's properties (arrays zlib'd)."""
    out = bytearray()
    for code, v in values:
        out += code
        if code in _SCALAR:
            out += struct.pack(_SCALAR[code], v)
        elif code in _ARRAY:
            raw = struct.pack(f"<{len(v)}{_ARRAY[code]}", *v)
            packed = zlib.compress(raw)
            out += struct.pack("<III", len(v), 1, len(packed)) + packed
        else:
            out += struct.pack("<I", len(v)) + v
    record["props"] = bytes(out)
    record["count"] = len(values)


def string(s):
    b = s.encode()
    return b"S" + struct.pack("<I", len(b)) + b


def property_name(record):
    """The name of a Properties70 `P` record (its first string), or b""."""
    data = record["props"]
    if not data or data[:1] != b"S":
        return b""
    (n,) = struct.unpack_from("<I", data, 1)
    return data[5:5 + n]
