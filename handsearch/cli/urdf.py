"""``handsearch import-urdf`` and the URDF options of ``analyze``, ``actuators`` and ``check``.

``handsearch import-urdf FILE.urdf --palm LINK --tip FRAME [--tip FRAME ...] -o hand.yaml``
writes the hand file of a URDF (or MJCF ``.xml``) hand (:mod:`handsearch.model.urdf`);
``handsearch analyze FILE.urdf --palm LINK --tip FRAME ...`` analyses it directly, with the
same result as analysing the written file.

Examples
--------
>>> p = argparse.ArgumentParser()
>>> add_source_options(p)
>>> a = p.parse_args(["--q", "j1=0.5", "--q", "j.2=-1", "--tip-offset", "0,0,0.02"])
>>> joint_values(a.q), offsets(a.tip_offset)
({'j1': 0.5, 'j.2': -1.0}, [(0.0, 0.0, 0.02)])
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from handsearch.errors import HandsearchError

__all__ = ["ROBOT_SUFFIXES", "add_parser", "add_source_options", "cmd_import", "joint_values", "load_source", "offsets"]

ROBOT_SUFFIXES = (".urdf", ".xml")  #: files read through Pinocchio (``.xml``: MJCF)


def add_source_options(p: argparse.ArgumentParser, required: bool = False) -> None:
    """The options that pick a hand out of a URDF/MJCF file."""
    g = p.add_argument_group("URDF / MJCF input (when the hand is a .urdf or .xml file)")
    g.add_argument("--palm", required=required, metavar="LINK",
                   help="link taken as the palm (its frame is the palm frame)")
    g.add_argument("--tip", action="append", default=[], metavar="FRAME", required=required,
                   help="fingertip frame, one per finger (repeat)")
    g.add_argument("--q", action="append", default=[], metavar="NAME=VALUE",
                   help="joint value of the imported pose (radians, file lengths); repeat; default: the generic pose")
    g.add_argument("--tip-offset", action="append", default=[], metavar="X,Y,Z",
                   help="contact point in the tip frame (file lengths): once for every tip, or once per tip; "
                   "write --tip-offset=-0.01,0,0 for a leading minus")
    g.add_argument("--contact", default="point", choices=("point", "soft", "rigid", "sliding"),
                   help="contact type of every tip (soft, sliding: normal towards the contacts' centroid)")
    g.add_argument("--name", default=None, help="hand name (default: the robot's name)")


def joint_values(items) -> dict[str, float]:
    """``["NAME=VALUE", ...]`` as a mapping (the last ``=`` splits)."""
    out: dict[str, float] = {}
    for it in items:
        name, sep, val = it.rpartition("=")
        try:
            if not sep or not name:
                raise ValueError
            out[name] = float(val)
        except ValueError:
            raise HandsearchError(f"--q: must be NAME=VALUE with a number, got '{it}'") from None
    return out


def offsets(items) -> list[tuple[float, float, float]]:
    """``["X,Y,Z", ...]`` as vectors."""
    out = []
    for it in items:
        try:
            v = tuple(float(x) for x in it.split(","))
            if len(v) != 3:
                raise ValueError
        except ValueError:
            raise HandsearchError(f"--tip-offset: must be X,Y,Z (three numbers), got '{it}'") from None
        out.append(v)
    return out


def _import(args, command: str = ""):
    from handsearch.model.urdf import import_text

    if not args.palm or not args.tip:
        raise HandsearchError(f"{args.hand}: a URDF/MJCF hand needs --palm LINK and at least one --tip FRAME")
    return import_text(args.hand, args.palm, args.tip, joint_values(args.q), offsets(args.tip_offset),
                       args.contact, args.name, command=command)


def load_source(args):
    """The hand of ``args.hand``: a hand file, or a URDF/MJCF file with the source options."""
    if Path(args.hand).suffix.lower() in ROBOT_SUFFIXES:
        return _import(args).hand
    given = [o for o, v in (("--palm", args.palm), ("--tip", args.tip), ("--q", args.q),
                            ("--tip-offset", args.tip_offset)) if v]
    if given:
        raise HandsearchError(f"{args.hand}: {', '.join(given)} apply only to .urdf and .xml (MJCF) files")
    from handsearch.model.handfile import load_hand

    return load_hand(args.hand)


def _command(args) -> str:
    """The import-urdf command line that reproduces ``args`` (written into the hand file)."""
    words = ["handsearch", "import-urdf", args.hand, "--palm", args.palm]
    for t in args.tip:
        words += ["--tip", t]
    words += [w for v in args.q for w in ("--q", v)]
    words += [f"--tip-offset={v}" for v in args.tip_offset]
    if args.contact != "point":
        words += ["--contact", args.contact]
    if args.name:
        words += ["--name", args.name]
    if args.output:
        words += ["-o", args.output]
    return shlex.join(words)


def cmd_import(args) -> int:
    from handsearch.cli._text import wrote
    from handsearch.core.files import atomic_write

    imp = _import(args, command=_command(args))
    if args.output in (None, "-"):
        sys.stdout.write(imp.text)
        return 0
    out = Path(args.output)
    if out.suffix.lower() not in (".yaml", ".yml"):
        raise HandsearchError(f"-o: the hand file must end in .yaml or .yml, got '{args.output}'")
    atomic_write(out, imp.text)
    h = imp.hand
    wrote(out, f"{h.name}, {len(h.fingers)} fingers, {len(h.joints)} joints, {len(h.couplings)} couplings, "
          f"actuated {', '.join(h.actuated)}")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser(
        "import-urdf", help="write the hand file of a URDF (or MJCF .xml) hand",
        description="Read a robot description (URDF, or MJCF .xml) through Pinocchio and write the hand file of "
        "the hand it describes: the chains from the palm link to each fingertip frame, the pose (--q), the "
        "contacts; mimic joints become couplings. FILE may be DIST:SUFFIX, a file an installed distribution ships "
        "(e.g. example-robot-data:panda_description/urdf/panda.urdf).")
    p.add_argument("hand", metavar="FILE", help="robot description (.urdf; .xml for MJCF)")
    p.add_argument("-o", "--output", metavar="HAND.yaml", help="hand file to write (default: standard output)")
    add_source_options(p, required=True)
    p.set_defaults(func=cmd_import)
