"""Writes the whole screen of the X display $DISPLAY to a PNG file (argv[1]).

Reads the root window with Xlib's XGetImage through ctypes and encodes the PNG with
zlib, so that it needs nothing beyond libX11 and Python (no xwd, no PIL).
"""

import ctypes
import struct
import sys
import zlib


def main(path):
    xlib = ctypes.CDLL("libX11.so.6")
    xlib.XOpenDisplay.restype = ctypes.c_void_p
    xlib.XDefaultRootWindow.restype = ctypes.c_ulong
    xlib.XDefaultRootWindow.argtypes = [ctypes.c_void_p]
    xlib.XGetImage.restype = ctypes.c_void_p
    xlib.XGetImage.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int, ctypes.c_int,
                               ctypes.c_uint, ctypes.c_uint, ctypes.c_ulong, ctypes.c_int]
    xlib.XGetPixel.restype = ctypes.c_ulong
    xlib.XGetPixel.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
    display = xlib.XOpenDisplay(None)
    if not display:
        sys.exit("cannot open the X display")
    root = xlib.XDefaultRootWindow(display)

    for name in ("XDisplayWidth", "XDisplayHeight"):
        getattr(xlib, name).argtypes = [ctypes.c_void_p, ctypes.c_int]
    width, height = xlib.XDisplayWidth(display, 0), xlib.XDisplayHeight(display, 0)
    all_planes, z_pixmap = 0xFFFFFFFF, 2
    image = xlib.XGetImage(display, root, 0, 0, width, height, all_planes, z_pixmap)
    # XImage: width, height, xoffset, format, data (char*), byte_order, bitmap_unit,
    # bitmap_bit_order, bitmap_pad, depth, bytes_per_line, bits_per_pixel, ...
    fields = ctypes.cast(image, ctypes.POINTER(ctypes.c_int))
    data = ctypes.cast(image, ctypes.POINTER(ctypes.c_void_p))[2]  # after 4 ints
    bytes_per_line = fields[11]
    raw = ctypes.string_at(data, bytes_per_line * height)
    rows = []
    for y in range(height):
        line = raw[y * bytes_per_line:y * bytes_per_line + 4 * width]
        rgb = bytearray(3 * width)
        rgb[0::3], rgb[1::3], rgb[2::3] = line[2::4], line[1::4], line[0::4]  # BGRX
        rows.append(b"\x00" + bytes(rgb))

    def chunk(kind, payload):
        return (struct.pack(">I", len(payload)) + kind + payload
                + struct.pack(">I", zlib.crc32(kind + payload) & 0xFFFFFFFF))

    with open(path, "wb") as out:
        out.write(b"\x89PNG\r\n\x1a\n")
        out.write(chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)))
        out.write(chunk(b"IDAT", zlib.compress(b"".join(rows), 9)))
        out.write(chunk(b"IEND", b""))


if __name__ == "__main__":
    main(sys.argv[1])
