#!/usr/bin/env python3
"""Prints the constant tables of src/numerics/fastmath.rs, computed with 60-digit
decimal arithmetic (Python's decimal module) and rounded to the nearest double.

exp: 2^(j/128) = H_j (1 + T_j) for j = 0..127, H_j the nearest double, T_j the
nearest double to the relative remainder.
ln: for bucket b = 0..127 of the top 7 mantissa bits of m (m in [1, 1.4140625)
for b < 53, m/2 for b >= 53), J_b = round(128 / centre), so that 1/c = J_b/128
has 8 bits, and -ln(J_b/128) as hi + lo with hi on the grid of 2^-43 (so that
k ln2_hi + hi is exact); rows are in the order i = (b - 53) mod 128 that the
bits of x minus those of 0.70703125 give.
Run: python3 scripts/fastmath_tables.py > /tmp/tables.rs
"""
from decimal import Decimal, getcontext
import math
import struct

getcontext().prec = 60
LN2 = Decimal(2).ln()


def bits(x):
    return struct.unpack('<Q', struct.pack('<d', x))[0]


def split(v):
    hi = float(v)
    return hi, float(v - Decimal(hi))


def rounded_bits(v, sig):
    """v rounded to `sig` significant bits, as a double."""
    e = 0
    while v >= 2:
        v /= 2
        e += 1
    while v < 1:
        v *= 2
        e -= 1
    m = (v * (Decimal(2) ** (sig - 1))).to_integral_value()
    return float(m * Decimal(2) ** (e - sig + 1))


def consts():
    ln2n = LN2 / 128
    hi = rounded_bits(ln2n, 35)
    print(f"const INV_LN2_N: f64 = f64::from_bits({bits(float(128 / LN2)):#018x});")
    print(f"const LN2_N_HI: f64 = f64::from_bits({bits(hi):#018x});")
    print(f"const LN2_N_LO: f64 = f64::from_bits({bits(float(ln2n - Decimal(hi))):#018x});")
    hi = rounded_bits(LN2, 42)
    print(f"const LN2_HI: f64 = f64::from_bits({bits(hi):#018x});")
    print(f"const LN2_LO: f64 = f64::from_bits({bits(float(LN2 - Decimal(hi))):#018x});")


def exp_table():
    print("/// `(bits(H_j), bits(T_j))` with `2^(j/128) = H_j (1 + T_j)`.")
    print("const EXP_TABLE: [(u64, u64); 128] = [")
    for j in range(128):
        v = (Decimal(j) / 128 * LN2).exp()
        h = float(v)
        t = float((v - Decimal(h)) / Decimal(h))
        print(f"    ({bits(h):#018x}, {bits(t):#018x}),")
    print("];")


def ln_table():
    print("/// `(J / 128, bits(hi), bits(lo))` for row `i` (mantissa bucket `b = (i + 53) mod 128`),")
    print("/// `hi + lo = −ln(J / 128)`, `hi` a multiple of 2⁻⁴³.")
    print("const LN_TABLE: [(f64, u64, u64); 128] = [")
    for i in range(128):
        b = (i + 53) % 128
        c = 1 + (Decimal(b) + Decimal("0.5")) / 128
        if b >= 53:
            c /= 2
        j = int((128 / c).to_integral_value())
        v = -(Decimal(j) / 128).ln()
        # For k = 0, ln_core's FastTwoSum(hi, r) needs exponent(hi) >= exponent(r).
        lo_m, hi_m = 1 + Decimal(b) / 128, 1 + Decimal(b + 1) / 128
        if b >= 53:
            lo_m, hi_m = lo_m / 2, hi_m / 2
        r_max = max(abs(lo_m * j / 128 - 1), abs(hi_m * j / 128 - 1))
        assert j == 128 or math.frexp(float(v))[1] >= math.frexp(float(r_max))[1], b
        hi = float((v * 2**43).to_integral_value() / Decimal(2**43))
        lo = float(v - Decimal(hi))
        print(f"    ({j / 128!r}, {bits(hi):#018x}, {bits(lo):#018x}),")
    print("];")


consts()
exp_table()
ln_table()
