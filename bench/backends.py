"""Backend throughput benchmark: `python bench/backends.py [--batch 64 256 1024] [--out F]`.

The same as `skaterl bench`; prints the table and writes JSON (default bench/results.json).
"""

import argparse

import skaterl  # noqa: F401
from skaterl.perf import backends

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--batch", type=int, nargs="+", default=[64, 256, 1024])
    parser.add_argument("--backends", nargs="+", default=None)
    parser.add_argument("--steps", type=int, default=10,
                        help="control steps timed per row (at least: small batches time "
                             "enough for 25,000 physics steps)")
    parser.add_argument("--out", default="bench/results.json")
    args = parser.parse_args()
    print(backends.HEADER)
    result = backends.run(backends=args.backends, batch_sizes=tuple(args.batch),
                          control_steps=args.steps, out=args.out)
    print()
    print(backends.format_table(result))
