"""Writes an MCAP log with the Python `mcap` package (default zstd chunks) for hydrac's tests.

The log holds an ARX-simulated input/output pair with known parameters:
    y(t) = -a1 y(t-1) - ... - a_na y(t-na) + b0 u(t-1) + ... + b_nb u(t-1-nb) + h + e(t)
with a seeded PRBS input u (+-amp, each level held `hold` samples) and white Gaussian
equation noise e of standard deviation `noise`. With --integrate the ARX output is a
velocity and the log stores the position p(t) = p(t-1) + dt * y(t) instead.

Topics (JSON messages, jsonschema schemas; log_time = k * dt in ns):
    /plant     {"theta2": y or p, "status": "ok"}   written first at each time
    /actuator  {"u": [u, 0.0]}                       written second
    /timing    {"controller_ns": 1000}               never read by the tests

--compression none|zstd|lz4 (default zstd, the package's default) and --chunk-size set
the chunking. Exit status 3 with a message if the `mcap` package is missing.
"""

import argparse
import json
import random
import sys

try:
    from mcap.writer import CompressionType, Writer
except ImportError:
    sys.stderr.write(
        "the Python package `mcap` is not installed for this interpreter "
        f"({sys.executable}); run the README's test command, which installs it "
        "(or: pip install mcap)\n"
    )
    sys.exit(3)


def floats(text):
    return [float(x) for x in text.split(",")] if text else []


def prbs(n, hold, amp, seed):
    """9-bit maximal-length LFSR (x^9 + x^5 + 1), each bit held `hold` samples."""
    state = (seed % 511) + 1
    out = []
    bit = 0
    for k in range(n):
        if k % hold == 0:
            bit = ((state >> 8) ^ (state >> 4)) & 1
            state = ((state << 1) | bit) & 0x1FF
        out.append(amp if bit else -amp)
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--out", required=True)
    p.add_argument("--a", type=floats, required=True)
    p.add_argument("--b", type=floats, required=True)
    p.add_argument("--h", type=float, default=0.0)
    p.add_argument("--n", type=int, default=4000)
    p.add_argument("--noise", type=float, default=1e-5)
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--dt", type=float, default=0.001)
    p.add_argument("--amp", type=float, default=5.0)
    p.add_argument("--hold", type=int, default=3)
    p.add_argument("--integrate", action="store_true")
    p.add_argument("--compression", choices=["zstd", "lz4", "none"], default="zstd")
    p.add_argument("--chunk-size", type=int, default=1024 * 1024)
    args = p.parse_args()

    rng = random.Random(args.seed)
    u = prbs(args.n, args.hold, args.amp, args.seed)
    na, nb = len(args.a), len(args.b) - 1
    y = [0.0] * args.n
    for t in range(args.n):
        acc = args.h + rng.gauss(0.0, args.noise)
        for i in range(1, na + 1):
            if t - i >= 0:
                acc -= args.a[i - 1] * y[t - i]
        for i in range(nb + 1):
            if t - 1 - i >= 0:
                acc += args.b[i] * u[t - 1 - i]
        y[t] = acc
    out = y
    if args.integrate:
        pos = 0.0
        out = []
        for v in y:
            pos += args.dt * v
            out.append(pos)

    dt_ns = round(args.dt * 1e9)
    with open(args.out, "wb") as f:
        w = Writer(f, chunk_size=args.chunk_size,
                   compression=CompressionType[args.compression.upper()])
        w.start(profile="", library="hydrac-tests-python")
        obj = json.dumps({"type": "object"}).encode()
        plant = w.register_channel(
            topic="/plant", message_encoding="json",
            schema_id=w.register_schema(name="Plant", encoding="jsonschema", data=obj))
        act = w.register_channel(
            topic="/actuator", message_encoding="json",
            schema_id=w.register_schema(name="Actuator", encoding="jsonschema", data=obj))
        timing = w.register_channel(
            topic="/timing", message_encoding="json",
            schema_id=w.register_schema(name="Timing", encoding="jsonschema", data=obj))
        for k in range(args.n):
            t = k * dt_ns
            w.add_message(plant, log_time=t, publish_time=t, sequence=k,
                          data=json.dumps({"theta2": out[k], "status": "ok"}).encode())
            w.add_message(act, log_time=t, publish_time=t, sequence=k,
                          data=json.dumps({"u": [u[k], 0.0]}).encode())
            w.add_message(timing, log_time=t, publish_time=t, sequence=k,
                          data=json.dumps({"controller_ns": 1000}).encode())
        w.finish()


if __name__ == "__main__":
    main()
