#!/usr/bin/env python3
"""Write OpenCRG test files from analytic surfaces, straight from the ASAM
OpenCRG 1.2 specification (documents/specification/3_Open_crg_data_format),
independently of the Rust reader: text fields of 10 (LRFI) or 20 (LDFI)
characters, 8 or 4 per 80-column record, each row starting a new record;
binary big-endian IEEE f32 (KRBI) or f64 (KDBI) rows packed one after the
other, the last 80-byte record padded with NaN. The binary files hold the
numbers the text files print (KRBI: as f32, the `real` of LRFI), so text and
binary files of the same surface must read identically.

Surface (analytic.*.crg): grid z(u, v) = A*sin(2*pi*(u - U0)/LAMBDA) + E*v at
long sections v = -1.5 ... 1.5 m every 0.5 m; reference line phi rising
linearly (constant curvature KAPPA to the left), banking B0 + B1*(u - U0)
(negative: the left side lower), a constant slope (grade) of 1 %.
The phi of row i is the heading of the piece from row i-1 to row i (row 0
unused), as crg_read.m reads it: phi_i = PHI0 + KAPPA*(u_i - DU/2 - U0).

Run: python3 make_crg.py   (writes the .crg files beside it)
"""
import math
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))

U0, DU, NU = 100.0, 0.25, 241          # u = 100 ... 160 m
VS = [-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5]
A, LAMBDA, E = 0.01, 8.0, 0.004
KAPPA, PHI0 = 1.0 / 250.0, 0.3
B0, B1 = -0.025, 0.01 / 60.0
SLOPE = 0.01
NAN = float("nan")


def u_of(i):
    return U0 + i * DU


def rows():
    """Channels: phi, banking, slope, then the long sections."""
    out = []
    for i in range(NU):
        u = u_of(i)
        phi = NAN if i == 0 else PHI0 + KAPPA * (u - DU / 2 - U0)
        slope = NAN if i == 0 else SLOPE
        bank = B0 + B1 * (u - U0)
        z = [A * math.sin(2 * math.pi * (u - U0) / LAMBDA) + E * v for v in VS]
        out.append([phi, bank, slope] + z)
    return out


def header(fmt, title):
    lines = [
        "$CT",
        title,
        "written by make_crg.py from an analytic surface (roadwear tests)",
        "$",
        "$ROAD_CRG",
        "REFERENCE_LINE_START_U   = %.6f" % U0,
        "REFERENCE_LINE_END_U     = %.6f" % u_of(NU - 1),
        "REFERENCE_LINE_INCREMENT = %.6f" % DU,
        "LONG_SECTION_V_RIGHT     = %.6f    ! right border" % VS[0],
        "LONG_SECTION_V_LEFT      = %.6f    ! left border" % VS[-1],
        "$!*****************************************************",
        "$KD_Definition",
        "#:%s" % fmt,
        "D:reference line phi,rad",
        "D:reference line banking,m/m",
        "D:reference line slope,m/m",
    ]
    lines += ["D:long section at v = %.3f,m" % v for v in VS]
    lines += ["$!*****************************************************", "$" * 40]
    return "\n".join(lines) + "\n"


def text_field(x, width):
    if math.isnan(x):
        return ("*missing*" if width == 10 else "*missing*").rjust(width)
    s = ("%10.7f" % x) if width == 10 else ("%20.13e" % x)
    assert len(s) == width, s
    return s


def write_text(name, fmt, width, data):
    per = 80 // width
    with open(os.path.join(HERE, name), "w", newline="\n") as f:
        f.write(header(fmt, "analytic surface, %s" % fmt))
        for row in data:
            for k in range(0, len(row), per):
                f.write("".join(text_field(x, width) for x in row[k:k + per]) + "\n")


def as_text(x, width):
    """The value a text field of `width` holds (NaN stays NaN)."""
    return NAN if math.isnan(x) else float(text_field(x, width))


def write_binary(name, fmt, code, size, data):
    # The values the text files print, so that LRFI and KRBI (LDFI and KDBI)
    # files hold the same numbers: a reader must give identical profiles.
    width = 10 if size == 4 else 20
    values = [as_text(x, width) for row in data for x in row]
    per = 80 // size
    pad = (-len(values)) % per
    values += [NAN] * pad
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(header(fmt, "analytic surface, %s" % fmt).encode("latin-1"))
        f.write(b"".join(struct.pack(">" + code, x) for x in values))


def write_left_low():
    """A level grid on a reference line banked with its left side 3 % lower
    (constant banking from the header, no banking channel), long sections
    by number."""
    lines = [
        "$CT",
        "left side lower: banking -0.03 m/m",
        "$",
        "$ROAD_CRG",
        "REFERENCE_LINE_INCREMENT = 0.5",
        "LONG_SECTION_V_RIGHT     = -1.0",
        "LONG_SECTION_V_INCREMENT = 0.5",
        "REFERENCE_LINE_START_B   = -0.03",
        "REFERENCE_LINE_END_B     = -0.03",
        "$",
        "$KD_Definition",
        "#:LRFI",
    ] + ["D:long section %d,m" % (k + 1) for k in range(5)] + ["$", "$$$$"]
    with open(os.path.join(HERE, "left_low.crg"), "w", newline="\n") as f:
        f.write("\n".join(lines) + "\n")
        for i in range(11):
            # missing values at both borders of some cross sections
            z = [0.001 * i + 0.002 * k for k in range(5)]
            if i % 3 == 1:
                z[0] = NAN
                z[4] = NAN
            f.write("".join(text_field(x, 10) for x in z) + "\n")


if __name__ == "__main__":
    d = rows()
    write_text("analytic_lrfi.crg", "LRFI", 10, d)
    write_text("analytic_ldfi.crg", "LDFI", 20, d)
    write_binary("analytic_krbi.crg", "KRBI", "f", 4, d)
    write_binary("analytic_kdbi.crg", "KDBI", "d", 8, d)
    write_left_low()
