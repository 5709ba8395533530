"""``handsearch bench``: throughput of the batched screen, in layouts per second per core.

Runs the screen of :mod:`handsearch.search.screen` on the first unique layouts of a design space
in one process (one core), with and without the generic-configuration walk, and prints
layouts/s.  ``python -m handsearch.cli.bench [SPACE] [--layouts N]`` works without the CLI.

Examples
--------
>>> r = bench("search_spaces/quickstart.yaml", layouts=64, repeat=1)
>>> sorted(r)
['layouts', 'rate_generic', 'rate_reference', 'space']
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np

from handsearch.search import generate
from handsearch.search.screen import screen
from handsearch.search.space import load_space

__all__ = ["add_parser", "bench", "main", "run"]


def bench(space: str = "search_spaces/two_finger.yaml", layouts: int = 4096, repeat: int = 3, seed: int = 0) -> dict:
    """Best-of-``repeat`` screen rates (layouts/s, one core) on ``layouts`` unique layouts."""
    cat = generate.catalog(load_space(space))
    rows = []
    for row in generate.iter_layouts(cat):
        rows.append(row)
        if len(rows) >= layouts:
            break
    L = np.array(rows)
    screen(cat, L[: min(8, len(L))], seed=seed)  # warm caches (choice arrays)
    out = {"space": space, "layouts": len(L)}
    for name, perturb in (("rate_generic", True), ("rate_reference", False)):
        best = np.inf
        for _ in range(repeat):
            t = time.perf_counter()
            screen(cat, L, seed=seed, perturb=perturb)
            best = min(best, time.perf_counter() - t)
        out[name] = len(L) / best
    return out


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("space", nargs="?", default="search_spaces/two_finger.yaml", help="design-space file")
    p.add_argument("--layouts", type=int, default=4096, help="layouts per batch (default 4096)")
    p.add_argument("--repeat", type=int, default=3, help="repetitions, best kept (default 3)")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("bench", help="screen throughput in layouts/s per core")
    _arguments(p)
    p.set_defaults(func=run)
    return p


_ONE_THREAD = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def run(args) -> int:
    if any(os.environ.get(v) != "1" for v in _ONE_THREAD):
        # "per core" must mean one core: BLAS threads are fixed at import, so measure in a
        # child process whose BLAS runs single-threaded
        env = {**os.environ, **{v: "1" for v in _ONE_THREAD}}
        cmd = [sys.executable, "-m", "handsearch.cli.bench", args.space, "--layouts", str(args.layouts),
               "--repeat", str(args.repeat)]
        return subprocess.run(cmd, env=env, check=False).returncode
    load_space(args.space)  # bad input: one line and exit 2, before any work
    r = bench(args.space, args.layouts, args.repeat)
    print(f"{r['space']}: {r['layouts']} layouts per batch, one core (BLAS single-threaded)")
    print(f"  screen with generic-configuration walk  {r['rate_generic']:10.0f} layouts/s")
    print(f"  screen at the reference pose only       {r['rate_reference']:10.0f} layouts/s")
    return 0


def main(argv=None) -> int:
    from handsearch.cli.runner import run_guarded

    p = argparse.ArgumentParser(prog="handsearch bench")
    _arguments(p)
    return run_guarded(run, p.parse_args(argv))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
