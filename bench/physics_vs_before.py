"""Physics throughput of the skate scene beside the frozen model from before issue 13, per 20 ms
control step, in one run: `python bench/physics_vs_before.py [--batch 64 256 1024]
[--backends cpu] [--out bench/results_vs_before.json]`."""

import argparse
import pathlib

import skaterl  # noqa: F401
from skaterl.perf import backends

BEFORE = pathlib.Path(__file__).parent / "models/skate_before_issue13.xml"

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--batch", type=int, nargs="+", default=[64, 256, 1024])
    parser.add_argument("--backends", nargs="+", default=["cpu"])
    parser.add_argument("--out", default=str(BEFORE.parents[1] / "results_vs_before.json"))
    args = parser.parse_args()
    print(backends.HEADER)
    result = backends.run(backends=args.backends, batch_sizes=tuple(args.batch), out=args.out,
                          baseline=BEFORE)
    print()
    print(backends.format_table(result))
