#!/usr/bin/env python3
"""Golden bits of the transcendental functions the simulation calls (libm crate).

The simulation takes exp, ln, tan and pow from the pure-Rust `libm` crate so that the same
config and seed give the same bytes on every machine. `sim/tests/determinism.rs` pins the
bits libm returns on the inputs below; this script makes the inputs and checks the pinned
outputs against the mathematical truth (mpmath at 200 bits): each one must be the
correctly rounded value or within 1 ulp of it (libm ports FreeBSD's msun and musl, whose
sources document errors below 1 ulp for exp, expf, log, tan and pow). The composite functions (the f32 sigmoid, the Cauchy quantile
and the default structure sigmas) are checked by redoing their IEEE arithmetic with
numpy on the pinned libm outputs.

Steps (pip install mpmath==1.3.0 numpy):
  python3 make_libm_bits.py inputs      # writes libm_bits.json with inputs, outputs empty
  cargo test -p redrock-sim --test determinism -- --ignored regenerate_libm_bits
                                        # fills in libm's outputs (Rust)
  python3 make_libm_bits.py annotate    # adds the correctly rounded values and ulp errors
  python3 make_libm_bits.py check       # verifies the file (CI runs this)
"""

import json
import math
import random
import struct
import sys
from pathlib import Path

import mpmath
import numpy as np

HERE = Path(__file__).resolve().parent
FILE = HERE / "libm_bits.json"
mpmath.mp.prec = 200


def f64_bits(x: float) -> str:
    return f"0x{struct.unpack('<Q', struct.pack('<d', x))[0]:016x}"


def f32_bits(x) -> str:
    return f"0x{struct.unpack('<I', struct.pack('<f', float(x)))[0]:08x}"


def bits_f64(s: str) -> float:
    return struct.unpack("<d", struct.pack("<Q", int(s, 16)))[0]


def bits_f32(s: str) -> np.float32:
    return np.float32(struct.unpack("<f", struct.pack("<I", int(s, 16)))[0])


def to_f32(x: float) -> np.float32:
    return np.float32(x)


def inputs() -> dict:
    rng = random.Random(12)
    f32s = lambda xs: [f32_bits(to_f32(x)) for x in xs]
    # expf(-x) inside the sigmoid: neuron sums of weights in [-10, 10] times inputs.
    expf_special = [-100, -88.8, -88.72, -87.5, -20, -10, -3.5, -1, -0.5, -0.1, -1e-3, -1e-7,
                    0, 1e-7, 1e-3, 0.1, 0.5, 1, 2.25, 3.5, 10, 20, 50, 88.5, 88.72, 88.8, 100]
    expf_random = [rng.uniform(-40, 40) for _ in range(200)]
    sigmoid_in = expf_special + expf_random[:100]
    # exp(-d^2 / (2 sigma^2)) in world generation, d up to the base diagonal, the default sigmas.
    sigmas = [100.0, 70.331, 49.465, 34.789, 24.467, 17.208, 12.103, 8.512, 5.986]
    exp_special = [0.0, -1e-12, -0.125, -0.5, -1.0, -2.302585092994046, -10.0, -50.5,
                   -700.0, -708.5, -745.1, -746.0]
    exp_random = []
    for _ in range(200):
        d = rng.uniform(0, 283)
        s = rng.choice(sigmas)
        exp_random.append(-(d * d) * (1.0 / (2.0 * s * s)))
    # ln(u), u = 1 - uniform in (0, 1] with 53-bit uniforms, as rand draws them.
    log_special = [1.0, 0.5, 1 - 2**-53, 2**-53, 1e-300, 0.1, 0.3, 0.7, 0.999]
    log_random = [1.0 - (rng.getrandbits(53) * 2**-53) for _ in range(200)]
    # tan(pi (u - 1/2)) of the Cauchy quantile, u a 53-bit uniform in [0, 1).
    cauchy_u = [0.0, 2**-53, 1e-3, 0.1, 0.25, 0.4999, 0.5, 0.5001, 0.75, 0.9, 0.999, 1 - 2**-53]
    cauchy_u += [rng.getrandbits(53) * 2**-53 for _ in range(200)]
    tan_in = [math.pi * (u - 0.5) for u in cauchy_u]
    pow_in = [(6.0 / 100.0, 1.0 / 8.0)] + [(rng.uniform(0, 1), rng.uniform(0, 1)) for _ in range(20)]
    entries = []
    # Every sigmoid input's expf(-x) is pinned too: the sigmoid check below builds on it.
    expf_in = list(dict.fromkeys(f32s(expf_special + expf_random)
                                 + [f32_bits(-to_f32(x)) for x in sigmoid_in]))
    for x in expf_in:
        entries.append({"function": "expf", "input": [x], "output": None})
    for x in f32s(sigmoid_in):
        entries.append({"function": "sigmoid", "input": [x], "output": None})
    for x in exp_special + exp_random:
        entries.append({"function": "exp", "input": [f64_bits(x)], "output": None})
    for x in log_special + log_random:
        entries.append({"function": "log", "input": [f64_bits(x)], "output": None})
    for x in tan_in:
        entries.append({"function": "tan", "input": [f64_bits(x)], "output": None})
    for u in cauchy_u:
        entries.append({"function": "cauchy_quantile", "input": [f64_bits(u), f64_bits(0.1)],
                        "output": None})
    for x, y in pow_in:
        entries.append({"function": "pow", "input": [f64_bits(x), f64_bits(y)], "output": None})
    # The default structure sigmas: round3(100 * pow(0.06, 1/8)^k), k = 0..8, after s = 0.
    entries.append({"function": "default_sigmas", "input": [], "output": None})
    return {
        "about": "Pinned libm outputs; see make_libm_bits.py. Inputs and outputs are IEEE bit "
                 "patterns (f32: 8 hex digits, f64: 16).",
        "entries": entries,
    }


def round_to(x: mpmath.mpf, mantissa_bits: int, min_exp: int) -> float:
    """x correctly rounded (nearest, ties to even) to a binary format; finite results only."""
    if x == 0:
        return 0.0
    m, e = mpmath.frexp(x)  # x = m 2^e, 0.5 <= |m| < 1
    p = mantissa_bits if e - 1 >= min_exp else mantissa_bits - (min_exp - (e - 1))
    scaled = mpmath.ldexp(m, p)
    n = int(mpmath.floor(scaled))
    frac = scaled - n
    if frac > 0.5 or (frac == 0.5 and n % 2 == 1):
        n += 1
    return float(mpmath.ldexp(mpmath.mpf(n), e - p))


def cr_f64(x: mpmath.mpf) -> float:
    if abs(x) >= mpmath.mpf(2) ** 1024:
        return math.copysign(math.inf, float(mpmath.sign(x)))
    return round_to(x, 53, -1022)


def cr_f32(x: mpmath.mpf) -> np.float32:
    if abs(x) >= mpmath.mpf(2) ** 128 * (1 - mpmath.mpf(2) ** -25):
        return np.float32(math.copysign(math.inf, float(mpmath.sign(x))))
    return np.float32(round_to(x, 24, -126))


def ulps_f64(a: float, b: float) -> int:
    ia = struct.unpack("<q", struct.pack("<d", a))[0]
    ib = struct.unpack("<q", struct.pack("<d", b))[0]
    ia = ia if ia >= 0 else -(ia & 0x7FFF_FFFF_FFFF_FFFF)
    ib = ib if ib >= 0 else -(ib & 0x7FFF_FFFF_FFFF_FFFF)
    return abs(ia - ib)


def ulps_f32(a, b) -> int:
    ia = struct.unpack("<i", struct.pack("<f", float(a)))[0]
    ib = struct.unpack("<i", struct.pack("<f", float(b)))[0]
    ia = ia if ia >= 0 else -(ia & 0x7FFF_FFFF)
    ib = ib if ib >= 0 else -(ib & 0x7FFF_FFFF)
    return abs(ia - ib)


def powi(a: float, b: int) -> float:
    """f64::powi as compiler-builtins' __powidf2 computes it (binary powering, b >= 0)."""
    r = 1.0
    while True:
        if b & 1:
            r *= a
        b //= 2
        if b == 0:
            return r
        a *= a


def round3(x: float) -> float:
    # Rust's f64::round: half away from zero, on the exact double (x > 0 here).
    v = x * 1000.0
    r = math.floor(v)
    if v - r >= 0.5:
        r += 1
    return r / 1000.0


def expected(entry: dict, libm: dict) -> tuple:
    """(correctly rounded or exactly recomputed bits, ulp error of the pinned output)."""
    f, args, out = entry["function"], entry["input"], entry["output"]
    if f == "expf":
        x = mpmath.mpf(float(bits_f32(args[0])))
        cr = cr_f32(mpmath.exp(x))
        return f32_bits(cr), ulps_f32(bits_f32(out), cr)
    if f in ("exp", "log", "tan"):
        x = mpmath.mpf(bits_f64(args[0]))
        cr = cr_f64({"exp": mpmath.exp, "log": mpmath.log, "tan": mpmath.tan}[f](x))
        return f64_bits(cr), ulps_f64(bits_f64(out), cr)
    if f == "pow":
        x, y = (mpmath.mpf(bits_f64(a)) for a in args)
        cr = cr_f64(mpmath.power(x, y))
        return f64_bits(cr), ulps_f64(bits_f64(out), cr)
    # Composites: IEEE arithmetic redone with numpy on libm's pinned outputs; must be exact.
    with np.errstate(over="ignore"):
        if f == "sigmoid":
            x = bits_f32(args[0])
            e = bits_f32(libm[("expf", f32_bits(-x))])
            value = np.float32(1.0) / (np.float32(1.0) + e)
            return f32_bits(value), ulps_f32(bits_f32(out), value)
        if f == "cauchy_quantile":
            u, scale = bits_f64(args[0]), bits_f64(args[1])
            t = bits_f64(libm[("tan", f64_bits(math.pi * (u - 0.5)))])
            value = scale * t
            return f64_bits(value), ulps_f64(bits_f64(out), value)
    if f == "default_sigmas":
        ratio = bits_f64(libm[("pow", f64_bits(6.0 / 100.0), f64_bits(1.0 / 8.0))])
        sig = [0.0] + [round3(100.0 * powi(ratio, k)) for k in range(9)]
        return [f64_bits(s) for s in sig], max(ulps_f64(bits_f64(a), b) for a, b in zip(out, sig))
    raise ValueError(f"unknown function {f}")


def dump(doc: dict) -> str:
    """One entry per line (the Rust regeneration writes the same layout)."""
    lines = ",\n".join(json.dumps(e, separators=(",", ":")) for e in doc["entries"])
    return f'{{"about":{json.dumps(doc["about"])},\n"entries":[\n{lines}\n]}}\n'


def libm_table(doc: dict) -> dict:
    return {(e["function"], *e["input"]): e["output"] for e in doc["entries"]}


def main() -> int:
    mode = sys.argv[1] if len(sys.argv) > 1 else "check"
    if mode == "inputs":
        FILE.write_text(dump(inputs()))
        print(f"wrote {FILE}; now run the Rust regeneration")
        return 0
    doc = json.loads(FILE.read_text())
    libm = libm_table(doc)
    bad, counts = [], {}
    for e in doc["entries"]:
        if e["output"] is None:
            print(f"{FILE}: {e['function']} {e['input']} has no output: run the Rust regeneration")
            return 1
        cr, ulps = expected(e, libm)
        composite = e["function"] in ("sigmoid", "cauchy_quantile", "default_sigmas")
        allowed = 0 if composite else 1
        c = counts.setdefault(e["function"], [0, 0])
        c[0] += 1
        c[1] += ulps == 0
        if ulps > allowed:
            bad.append(f"{e['function']}{e['input']}: pinned {e['output']}, expected {cr} "
                       f"({ulps} ulp, at most {allowed} allowed)")
        if mode == "annotate":
            e["correctly_rounded" if not composite else "recomputed"] = cr
            e["ulp_error"] = ulps
        elif e.get("ulp_error") != ulps:
            bad.append(f"{e['function']}{e['input']}: annotation ulp_error {e.get('ulp_error')} "
                       f"but {ulps} measured now: run annotate")
    for f, (n, exact) in counts.items():
        print(f"{f:16} {n:4} values, {exact:4} correctly rounded (or exact), {n - exact} within 1 ulp")
    for b in bad:
        print("FAIL", b)
    if mode == "annotate" and not bad:
        FILE.write_text(dump(doc))
        print(f"annotated {FILE}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
