"""End-to-end PPO throughput vs physics alone: `python bench/train_throughput.py [--task skate]
[--preset cpu] [--set KEY=VALUE ...] [--out F]`. The same as `skaterl bench-train`."""

import skaterl  # noqa: F401
from skaterl import cli

if __name__ == "__main__":
    import sys
    sys.exit(cli.main(["bench-train", *sys.argv[1:]]))
