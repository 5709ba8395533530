"""Command line: ``handsearch analyze | actuators | check | enumerate | search | report | bench``.

Layer 8, the command line: ``handsearch COMMAND``; ``main(argv) -> int``.  May import
every layer; nothing imports it.

``main(argv) -> int`` so tests call it in-process.  Bad input (a broken file, an
unknown name, a malformed motion expression) prints one line on stderr and returns 2.

Examples
--------
>>> main(["check", "search_spaces/hands/2F-2RR.yaml", "--motion", "G(y)*R(C1,c1c2)", "--json"])  # doctest: +ELLIPSIS
{
  "motion": "{G(y)}·{R(C1, c1c2)}",
  "verdict": "finite",
...
0
"""

from __future__ import annotations

import argparse
import sys

from handsearch import __version__
from handsearch.cli.runner import run_guarded

__all__ = ["EXAMPLES", "build_parser", "main"]

EXAMPLES = """\
examples:
  handsearch analyze search_spaces/hands/2F-2RR.yaml --derivation
  handsearch actuators search_spaces/hands/3F-3RR.yaml --size 3
  handsearch enumerate search_spaces/quickstart.yaml --out results/quickstart
  handsearch search search_spaces/three_finger_continuous.yaml --timeout 30m --jobs 4

output: the data (summaries, tables, JSON) on stdout; progress, notices, errors and a
'wrote PATH' line for every file written on stderr. Tables fit the terminal (--wide:
whole). 'handsearch COMMAND --help' lists a command's options.
"""


def build_parser() -> argparse.ArgumentParser:
    # the command modules are imported here, not with the package, so that each can also
    # run on its own (``python -m handsearch.cli.bench``) without being imported twice
    from handsearch.cli import bench, bench_cluster, bench_front, bench_search, hand, urdf
    from handsearch.cli import enumerate as enumerate_cmd
    from handsearch.cli import search as search_cmd

    p = argparse.ArgumentParser(
        prog="handsearch",
        description="What can an object held in a robot hand's fingertips do?\n"
        "Hervé-group analysis of hands and a design-space search.",
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"handsearch {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    hand.add_parsers(sub)
    enumerate_cmd.add_parser(sub)
    search_cmd.add_parser(sub)
    bench.add_parser(sub)
    urdf.add_parser(sub)
    bench_search.add_parser(sub)
    bench_front.add_parser(sub)
    bench_cluster.add_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return run_guarded(args.func, args)
    except BrokenPipeError:  # output piped into `head` and the like
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print("handsearch: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
