#!/usr/bin/env python3
"""Saves the camera band the bring-up mode (selector 3) dumps as a PNG.

Python standard library only (zlib, struct). The bring-up report prints

    band=begin columns=160 rows=8 format=rgb565be
    band_row=0 <columns x 4 hex digits: each pixel's two bus bytes, high byte first>
    ...
    band=end crc32=<zlib's crc32 of all the bytes, 8 hex digits>

(`epuck2::bringup::dump_band`). This script reads a saved console log (or a serial
port, or stdin), checks the rows and the CRC, and writes an RGB PNG, each band pixel
scaled up (default x4 horizontally, x16 vertically: the band is 160 x 8 pixels, each
sampling 4 x 4 sensor pixels, so x4 / x4 gives the sensor's aspect; the extra
vertical x4 makes the thin band easy to see).

    python3 band2png.py bringup.log band.png
    python3 band2png.py /dev/ttyACM1 band.png      # reads until band=end
    python3 band2png.py --self-test

Exit status 1 with a message when no complete band is found or its CRC differs.
"""

import struct
import sys
import zlib


class BandError(Exception):
    """The log holds no complete, intact band."""


def _clean(line):
    # Log lines end with CR LF NUL (the link's segment delimiter); a terminal log may
    # also carry "robot: " prefixes from sim-host operator.
    line = line.replace("\0", "").strip()
    if line.startswith("robot: "):
        line = line[len("robot: "):]
    return line


def parse_band(lines):
    """The band's (columns, rows, bytes) from log lines; raises BandError."""
    columns = rows = None
    data = {}
    for raw in lines:
        line = _clean(raw)
        if line.startswith("band=begin"):
            fields = dict(f.split("=", 1) for f in line.split()[1:] if "=" in f)
            try:
                columns, rows = int(fields["columns"]), int(fields["rows"])
            except (KeyError, ValueError) as e:
                raise BandError("band=begin without columns/rows: %r" % line) from e
            if fields.get("format") != "rgb565be":
                raise BandError("unknown format %r" % fields.get("format"))
            if not (0 < columns <= 4096 and 0 < rows <= 4096):
                raise BandError("implausible size %dx%d" % (columns, rows))
            data = {}
        elif line.startswith("band_row=") and columns is not None:
            head, _, hexes = line.partition(" ")
            try:
                r = int(head.split("=", 1)[1])
                row = bytes.fromhex(hexes.strip())
            except ValueError as e:
                raise BandError("bad row line: %r" % line[:60]) from e
            if len(row) != 2 * columns:
                raise BandError("row %d has %d bytes, not %d" % (r, len(row), 2 * columns))
            data[r] = row
        elif line.startswith("band=end") and columns is not None:
            if sorted(data) != list(range(rows)):
                raise BandError("rows %s, expected 0..%d" % (sorted(data), rows - 1))
            blob = b"".join(data[r] for r in range(rows))
            try:
                want = int(line.split("crc32=", 1)[1].split()[0], 16)
            except (IndexError, ValueError) as e:
                raise BandError("band=end without crc32") from e
            got = zlib.crc32(blob) & 0xFFFFFFFF
            if got != want:
                raise BandError("crc32 %08x, the robot sent %08x: bytes lost" % (got, want))
            return columns, rows, blob
    raise BandError("no complete band (band=begin ... band=end) in the input")


def rgb565_to_rgb8(hi, lo):
    """One RGB565 pixel (its high and low byte) as 8-bit R, G, B (bit replication)."""
    v = (hi << 8) | lo
    r, g, b = (v >> 11) & 0x1F, (v >> 5) & 0x3F, v & 0x1F
    return (r << 3) | (r >> 2), (g << 2) | (g >> 4), (b << 3) | (b >> 2)


def png_bytes(columns, rows, blob, sx=4, sy=16):
    """An RGB PNG of the band, each pixel sx x sy."""
    out_rows = []
    for r in range(rows):
        row = blob[2 * columns * r: 2 * columns * (r + 1)]
        line = bytearray()
        for c in range(columns):
            line += bytes(rgb565_to_rgb8(row[2 * c], row[2 * c + 1])) * sx
        out_rows.extend([b"\x00" + bytes(line)] * sy)  # filter type 0 per scanline

    def chunk(kind, payload):
        return (struct.pack(">I", len(payload)) + kind + payload
                + struct.pack(">I", zlib.crc32(kind + payload) & 0xFFFFFFFF))

    ihdr = struct.pack(">IIBBBBB", columns * sx, rows * sy, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
            + chunk(b"IDAT", zlib.compress(b"".join(out_rows), 9)) + chunk(b"IEND", b""))


def read_png(data):
    """(width, height, rows of RGB bytes) of a PNG this script wrote (self-test)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, width, height = 8, b"", None, None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos:pos + 4])
        kind, payload = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        (crc,) = struct.unpack(">I", data[pos + 8 + n:pos + 12 + n])
        assert zlib.crc32(kind + payload) & 0xFFFFFFFF == crc, kind
        if kind == b"IHDR":
            width, height = struct.unpack(">II", payload[:8])
            assert payload[8:] == b"\x08\x02\x00\x00\x00"
        elif kind == b"IDAT":
            idat += payload
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = 1 + 3 * width
    assert len(raw) == stride * height
    return width, height, [raw[i * stride + 1:(i + 1) * stride] for i in range(height)]


def self_test():
    # A 4 x 2 band: pure red, green, blue, white; then black, mid grey, and two
    # pixels whose bytes check the byte order (0x1234 = R 2, G 17, B 20 in 5/6/5).
    px = [0xF800, 0x07E0, 0x001F, 0xFFFF, 0x0000, 0x8410, 0x1234, 0x4321]
    blob = b"".join(struct.pack(">H", p) for p in px)
    rows_hex = [blob[0:8].hex(), blob[8:16].hex()]
    log = ["boot=firmware-epuck2\r\n\0",
           "band=begin columns=4 rows=2 format=rgb565be\r\n\0",
           "band_row=0 %s\r\n\0" % rows_hex[0],
           "robot: band_row=1 %s" % rows_hex[1],
           "band=end crc32=%08x\r\n\0" % (zlib.crc32(blob) & 0xFFFFFFFF),
           "bringup.band=ok columns=4 rows=2"]
    columns, rows, got = parse_band(log)
    assert (columns, rows, got) == (4, 2, blob)
    assert rgb565_to_rgb8(0xF8, 0x00) == (255, 0, 0)
    assert rgb565_to_rgb8(0x07, 0xE0) == (0, 255, 0)
    assert rgb565_to_rgb8(0x00, 0x1F) == (0, 0, 255)
    assert rgb565_to_rgb8(0xFF, 0xFF) == (255, 255, 255)
    assert rgb565_to_rgb8(0x12, 0x34) == ((2 << 3) | 0, (17 << 2) | 1, (20 << 3) | 5)
    w, h, img = read_png(png_bytes(columns, rows, got, sx=2, sy=3))
    assert (w, h) == (8, 6)
    assert img[0][:6] == bytes([255, 0, 0, 255, 0, 0]), "row 0 starts red, twice"
    assert img[2] == img[0] and img[3] != img[0], "each band row three times"
    assert img[3][6:9] == bytes(rgb565_to_rgb8(0x84, 0x10)), "grey"
    # Damaged inputs are refused with a reason.
    bad_crc = log[:4] + ["band=end crc32=00000000"]
    missing_row = log[:2] + log[3:5]
    short_row = log[:2] + ["band_row=0 f800"] + log[3:5]
    for name, lines in [("crc", bad_crc), ("missing row", missing_row),
                        ("short row", short_row), ("nothing", ["hello"])]:
        try:
            parse_band(lines)
        except BandError:
            continue
        raise AssertionError("a band with a bad %s was accepted" % name)
    print("band2png.py self-test: ok (parse, colours, PNG round trip, 4 damaged inputs refused)")


def main(argv):
    if argv[1:] == ["--self-test"]:
        self_test()
        return 0
    if len(argv) != 3:
        print(__doc__.strip().split("\n\n")[0], file=sys.stderr)
        print("usage: band2png.py LOG|PORT|- OUT.png | --self-test", file=sys.stderr)
        return 2
    source, target = argv[1], argv[2]
    try:
        if source == "-":
            columns, rows, blob = parse_band(sys.stdin)
        else:
            # A serial port is read line by line until band=end, like a file.
            with open(source, "r", encoding="ascii", errors="replace", newline="") as f:
                columns, rows, blob = parse_band(
                    piece for line in f for piece in line.split("\n"))
    except (BandError, OSError) as e:
        print("band2png.py: %s" % e, file=sys.stderr)
        return 1
    with open(target, "wb") as f:
        f.write(png_bytes(columns, rows, blob))
    print("band2png.py: %s: %dx%d band, crc ok, saved as %dx%d" % (
        target, columns, rows, columns * 4, rows * 16))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
