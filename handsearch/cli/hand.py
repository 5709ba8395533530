"""The hand commands: ``analyze``, ``actuators`` and ``check`` (parsers and runners)."""

from __future__ import annotations

import json

from handsearch.cli._text import Column, table, terminal_width, wrap, wrap_all, wrote
from handsearch.errors import HandsearchError

__all__ = ["add_parsers", "cmd_actuators", "cmd_analyze", "cmd_check"]


def _hand(args):
    from handsearch.cli.urdf import load_source

    return load_source(args)


# --------------------------------------------------------------------------- analyze
def _fmt_verdict(v: str) -> str:
    return {
        "finite": "finite: holds for finite displacements (checked numerically)",
        "first-order": "first-order: only the tangent spaces agree (checked numerically)",
        "no": "no: the numeric check rejects it",
        "numeric": "numeric description (no exact product of subgroups found)",
        "inconclusive": "inconclusive: the hand is too close to a singular pose at the reference to decide",
    }.get(v, v)


def _analyze_text(res, show_derivation: bool, fmt: str) -> str:
    d = res.to_dict()
    lines = [f"{d['name']}"]
    lines.append(f"  object DOF          {d['object_dof']}   "
                 f"(generic; CGK mobility {d['cgk_mobility']}, idle DOF {d['idle_dof']})")
    lines.append(f"  motion              {d['motion']}")
    if d["motion_description"] and d["motion_description"] != d["motion"]:
        lines.append(f"                      {d['motion_description']}")
    lines.append(f"  verdict             {_fmt_verdict(d['motion_verdict'])}")
    lines.append(f"  actuated            {', '.join(d['actuated']) or '(none)'}")
    lines.append(f"  uncontrollable DOF  {d['uncontrollable_dof']}")
    lines.append(f"  uncontrollable      {d['uncontrollable_motion']}")
    if d["uncontrollable_description"] != d["uncontrollable_motion"]:
        lines.append(f"                      {d['uncontrollable_description']}")
    lines.append(f"  verdict             {_fmt_verdict(d['uncontrollable_verdict'])}")
    r = d["reference"]
    if d["reference_singular"]:
        lines.append(
            f"  reference pose      SINGULAR: object DOF {r['object_dof']}, idle DOF {r['idle_dof']}, "
            f"uncontrollable DOF {r['uncontrollable_dof']} (generic figures above)"
        )
    else:
        lines.append("  reference pose      regular (same figures as generic configurations near it)")
    for n in d["notes"]:
        lines.append(f"  note: {n}")
    if show_derivation:
        lines.append("")
        lines.append(_derivation_text(res, fmt))
    return "\n".join(lines)


def _derivation_text(res, fmt: str) -> str:
    from handsearch.report.derivation import render_derivation

    return render_derivation(res, fmt)


def _num(x: float, unit: str) -> str:
    """A signed figure of a range: ``−23.1°``, ``+3.243 mm`` (0.1° and 4 significant digits)."""
    sign = "−" if x < 0 else "+"
    if x == 0:
        return "0°" if unit == "deg" else f"0 {unit}"
    if unit == "deg":
        return f"{sign}{abs(x):.1f}°"
    return f"{sign}{abs(x):.4g} {unit}"


def _ranges_text(hand, ranges) -> list[str]:
    """One line per primitive (``twist  −23.1° … +31.4°  (ends: B2 upper limit; reach)``); a
    multi-dimensional primitive's workspace on its line, its generators under it."""
    if not ranges:
        return [f"{hand.name}: no library primitive moves the object (name one with --primitive)"]
    width = max(len(n) for n in ranges) + 2
    head = (f"{hand.name}: how far each primitive goes within the joint limits (lower bounds, witnessed; "
            "--json gives the joint values at each end)")
    lines = [head]
    for name, p in ranges.items():
        if len(p.generators) == 1 and p.workspace is None:
            g = p.generators[0]
            lines.append(f"  {name:<{width}}{_num(g.minus, g.unit)} … {_num(g.plus, g.unit)}  "
                         f"(ends: {g.ends['minus']}; {g.ends['plus']})")
            continue
        ws = p.workspace
        n = ws.grid.get("cells_per_axis", 0) if ws is not None else 0
        head = f"  {name:<{width}}" + ("" if ws is None else f"workspace {ws.value:.4g} {ws.unit} "
                                       f"({ws.grid.get('reached', 0)} of {n ** len(p.generators)} grid nodes, "
                                       f"{n} a coordinate)")
        lines.append(head.rstrip() if ws is not None else head + ", ".join(g.generator for g in p.generators))
        for g in p.generators:
            lines.append(f"  {'':<{width}}  {g.generator:<9}{_num(g.minus, g.unit)} … {_num(g.plus, g.unit)}  "
                         f"(ends: {g.ends['minus']}; {g.ends['plus']})")
    return lines


def _cmd_ranges(args, hand) -> int:
    from handsearch.algebra.library import LIBRARY
    from handsearch.engine.ranges import primitive_ranges, to_json

    for n in args.primitive or ():
        if n not in LIBRARY:
            raise HandsearchError(f"--primitive: unknown primitive '{n}' (library: {', '.join(LIBRARY)})")
    names = list(dict.fromkeys(args.primitive)) if args.primitive else None
    ranges = primitive_ranges(hand, names, seed=args.seed)
    if args.json:
        print(json.dumps({"name": hand.name, "units": hand.units, **to_json(ranges)}, indent=2, ensure_ascii=False))
    else:
        print("\n".join(_ranges_text(hand, ranges)))
    return 0


def cmd_analyze(args) -> int:
    from handsearch.analysis.analyze import analyze

    if args.samples < 1:
        raise HandsearchError(f"--samples must be at least 1, got {args.samples}")
    hand = _hand(args)
    if args.ranges or args.primitive:
        return _cmd_ranges(args, hand)
    res = analyze(hand, seed=args.seed, samples=args.samples)
    if args.graph and res.graph is not None:
        from handsearch.report.graph import draw_graph

        draw_graph(res, args.graph)
        wrote(args.graph, "the graph of kinematic constraints")
    if args.json:
        print(json.dumps(res.to_dict(), indent=2, ensure_ascii=False))
    elif args.derivation and args.format != "text":
        print(_derivation_text(res, args.format))
    else:  # wrapped at the terminal's width, under a hanging indent
        print(wrap_all(_analyze_text(res, args.derivation, args.format)))
    if args.graph and res.graph is None:  # coupled hands: the reduction (and its graph) did not run
        raise HandsearchError(f"{args.hand}: --graph: no graph of kinematic constraints to draw "
                              "(the symbolic reduction did not run; see the notes)")
    return 0


# ------------------------------------------------------------------------- actuators
def cmd_actuators(args) -> int:
    from handsearch.analysis.actuators import actuator_sets

    hand = _hand(args)
    try:
        rep = actuator_sets(hand, args.size, seed=args.seed)
    except ValueError as exc:
        raise HandsearchError(f"{args.hand}: {exc}") from None
    if args.json:
        print(json.dumps(rep.to_dict(), indent=2, ensure_ascii=False))
        return 0
    for line in _actuators_text(rep):
        print(line)
    return 0


def _actuators_text(rep, width: int | None = None) -> list[str]:
    """One table: each subset, rigid or not at generic configurations and at the reference
    pose, and the motion it leaves."""
    width = terminal_width() if width is None else width
    subsets = rep.subsets()
    rigid = sum(d["uncontrollable_dof"] == 0 for d in subsets)
    at_ref = [d for d in subsets if d["reference_dof"]]
    head = (f"{rep.hand}: the {rep.total} subset{'s' if rep.total != 1 else ''} of {rep.size} of its actuators "
            f"{', '.join(rep.actuators) or '(none)'}; rigid when locked: {rigid} (generic), "
            f"{len(subsets) - len(at_ref)} at the reference pose")
    rows = []
    for d in subsets:
        if d["uncontrollable_dof"]:
            left = d["motion"] + (f": {d['description']}" if d["description"] and d["description"] != d["motion"]
                                  else "")
            if d["reference_dof"] and d["reference_motion"] != d["motion"]:
                left += f"; at the reference pose {d['reference_motion']}"
        elif d["reference_dof"]:
            left = f"{d['reference_motion']} (at the reference pose)"
        else:
            left = "-"
        ref = ("rigid" if not d["reference_dof"] else
               f"{d['reference_dof']} DOF, " + ("finite" if d["reference_finite"] else "first order"))
        rows.append({"subset": ", ".join(d["joints"]) or "(none)",
                     "generic": f"{d['uncontrollable_dof']} DOF" if d["uncontrollable_dof"] else "rigid",
                     "at the reference": ref, "motion left": left})
    cols = [Column("subset", "<", fit="wrap", min=12), Column("generic", "<"), Column("at the reference", "<"),
            Column("motion left", "<", fit="wrap", min=20)]
    return [*wrap(head, width), *table(rows, cols, width, sep="  "),
            *wrap("generic: at configurations near the reference pose (the figures analyze gives); at the reference: "
                  "at the pose itself, to first order (finite: that motion extends to finite displacements)", width)]


# ----------------------------------------------------------------------------- check
def _check_lines(res, indent: str) -> list[str]:
    return [
        f"{indent}claimed dimension   {res.claimed_dim}   (numeric DOF {res.object_dof})",
        f"{indent}verdict             {_fmt_verdict(res.verdict)}",
        f"{indent}claim ⊆ motion set  {res.contained}",
        f"{indent}motion set ⊆ claim  {res.includes}",
        f"{indent}residuals (scaled units, per sample scale):",
        f"{indent}  scale           " + "  ".join(f"{s:9.3g}" for s in res.scales),
        f"{indent}  claim in motion " + "  ".join(f"{r:9.2e}" for r in res.residual_claim_in_motion),
        f"{indent}  motion in claim " + "  ".join(f"{r:9.2e}" for r in res.residual_motion_in_claim),
    ]


def cmd_check(args) -> int:
    from handsearch.analysis.analyze import check_claim

    hand = _hand(args)
    locked = hand.actuated if args.locked else ()
    cc = check_claim(hand, args.motion, seed=args.seed, locked=locked)
    if args.json:
        print(json.dumps(cc.to_dict(), indent=2, ensure_ascii=False))
        return 0
    res = cc.reference
    what = "uncontrollable motion (actuated joints locked)" if args.locked else "object motion"
    print(f"{hand.name}: is the {what} near the reference equal to {res.motion}?")
    if cc.generic is None:
        print("\n".join(_check_lines(res, "  ")))
    else:
        print(f"  at the generic configuration analyze uses (reference pose singular): {cc.generic.verdict}")
        print("\n".join(_check_lines(cc.generic, "    ")))
        print(f"  at the singular reference pose itself: {res.verdict}")
        print("\n".join(_check_lines(res, "    ")))
    for n in cc.notes:
        print(f"  note: {n}")
    return 0


# ---------------------------------------------------------------------------- parser
def add_parsers(sub) -> None:
    """Register ``analyze``, ``actuators`` and ``check`` on an argparse sub-parsers object."""
    from handsearch.cli.urdf import add_source_options as urdf_options

    hand_help = "hand file (.yaml or .toml), or a robot file (.urdf; .xml for MJCF) with --palm and --tip"
    seed_help = "seed of the generic-configuration samples (default 0)"
    a = sub.add_parser(
        "analyze", help="object DOF, motion, uncontrollable motion of a hand file",
        description="Analyse a hand holding an object in its fingertips: the object's DOF, its motion as a product "
        "of Hervé subgroups (with the numeric check's verdict), the actuated joints and the uncontrollable "
        "motion left when they are locked. The figures are generic (configurations near the reference pose); "
        "a singular reference pose is said so.")
    a.add_argument("hand", help=hand_help)
    a.add_argument("--json", action="store_true", help="print the analysis as one JSON object")
    a.add_argument("--derivation", action="store_true", help="print the reduction step by step")
    a.add_argument("--format", choices=("text", "md", "latex"), default="text",
                   help="format of the derivation (default text)")
    a.add_argument("--graph", metavar="PNG", help="draw the graph of kinematic constraints to a PNG")
    a.add_argument("--seed", type=int, default=0, help=seed_help)
    a.add_argument("--samples", type=int, default=5, help="generic configurations sampled (default 5)")
    a.add_argument("--ranges", action="store_true",
                   help="instead: how far each library primitive the hand meets goes within the joint limits "
                   "(its range, both senses, why each end ends, the joint values there; see docs/ranges.md)")
    a.add_argument("--primitive", action="append", metavar="NAME",
                   help="with --ranges (implied): this library primitive only (repeatable), always reported, "
                   "0 with the reason where the object cannot move along it")
    urdf_options(a)
    a.set_defaults(func=cmd_analyze)

    b = sub.add_parser(
        "actuators", help="which K-subsets of actuators make the hand rigid when locked",
        description="Lock every K-subset of the hand's actuators (the 1-DOF joints, each rotation of a U; a "
        "coupling is one actuator) and print one table: is the locked hand rigid at generic configurations, "
        "and at the reference pose itself (to first order, and is that motion finite), and what motion is left.")
    b.add_argument("hand", help=hand_help)
    b.add_argument("--size", type=int, required=True, help="number of actuators locked (K)")
    b.add_argument("--json", action="store_true",
                   help="print the report as one JSON object (the table's rows under 'subsets')")
    b.add_argument("--seed", type=int, default=0, help=seed_help)
    urdf_options(b)
    b.set_defaults(func=cmd_actuators)

    c = sub.add_parser(
        "check", help="test a claimed composition of the object's motion",
        description="Test numerically whether the object's motion set near the reference pose (with --locked: "
        "the uncontrollable motion) equals a claimed product of subgroups: each set inside the other, to first "
        "order or for finite displacements, with the residuals.")
    c.add_argument("hand", help=hand_help)
    c.add_argument("--motion", required=True,
                   help="the claimed product of subgroups, e.g. '{G(y)}·{R(C1, c1c2)}' or 'G(y)*R(C1,c1c2)'")
    c.add_argument("--locked", action="store_true", help="test the uncontrollable motion (actuated joints locked)")
    c.add_argument("--json", action="store_true", help="print the verdict and residuals as one JSON object")
    c.add_argument("--seed", type=int, default=0, help=seed_help)
    urdf_options(c)
    c.set_defaults(func=cmd_check)
