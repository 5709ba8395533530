"""``handsearch bench``: the speed figures of issue 9 in one run, beside their baselines.

Parses the options, runs the measurements of :mod:`handsearch.bench.speed` (its docstring
lists the rows and how each is taken) in a child process whose BLAS runs single-threaded
(``per core`` must mean one core), and prints the table or its JSON.  Exit 1 when the
screen disagrees with the judge (on a row it does not flag ``ill_conditioned``) or with
Pinocchio, or an enumeration failed.

``python -m handsearch.cli.bench`` works without the CLI.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

from handsearch.bench.speed import BASELINES, RANGE_LIMITS, bench, passed, space_rate
from handsearch.core import kernels
from handsearch.errors import HandsearchError

__all__ = ["add_parser", "main", "run"]


def _table(r: dict) -> list[str]:
    rows = [
        ("three-finger screen, budget actuation (layouts/s/core)", "three_finger_budget_layouts_per_s_per_core", "ge"),
        ("two-finger screen, generic configurations (layouts/s/core)", "two_finger_layouts_per_s_per_core", "ge"),
        ("enumerate two_finger --jobs 2 (s)", "enumerate_two_finger_jobs2_s", "le"),
        ("enumerate three_finger (20,000 sampled), 2 cores (s)", "enumerate_three_finger_jobs2_s", "le"),
        ("peak RSS, this run and its enumerations (MB)", "peak_rss_mb", "le"),
        ("speed-up of --jobs 2 over --jobs 1", "speedup_jobs2_over_jobs1", "ge"),
        ("screen vs per-layout Pinocchio, same figures (ratio)", "ratio_vs_pinocchio", "ge"),
        ("two-finger screen, numpy path (layouts/s/core)", "two_finger_numpy_layouts_per_s_per_core", "ge"),
        ("two-finger range estimate, lift + twist (layouts/s/core)", "two_finger_ranges_layouts_per_s_per_core", "ge"),
        ("three-finger range estimate, lift + twist (layouts/s/core)", "three_finger_ranges_layouts_per_s_per_core",
         "ge"),
    ]
    out = [f"machine: {r['machine']}; {r['blas']}", f"screen kernels: {r['kernels_status']}",
           f"{'figure':60s} {'measured':>10s} {'baseline':>9s} {'ratio':>8s} {'target':>8s}  met"]
    for label, key, sense in rows:
        now, target = BASELINES[key]
        v = r.get(key)
        if v is None:
            out.append(f"{label:60s} {'not run':>10s} {now if now else '-':>9} {'':>8s} {target:>8}  -")
            continue
        limited = key.startswith(("enumerate_", "speedup_")) and r.get("enumerate_limit")
        if limited:  # a --limit run is no measure of the whole enumeration
            now = target = None
        ratio = "" if not now else (f"{v / now:7.1f}x" if sense == "ge" else f"{now / v:7.1f}x")
        met = "-" if target is None else ("yes" if ((v >= target) if sense == "ge" else (v <= target)) else "no")
        out.append(f"{label:60s} {v:10.1f} {now if now else '-':>9} {ratio:>8s} {target if target else '-':>8}  {met}")
    if r.get("enumerate_limit"):
        out.append(f"  (enumerate rows: --limit {r['enumerate_limit']} with --quick; no baseline applies)")
    for x in r.get("screen_samples", []):
        out.append(f"{x['space']}: {x['layouts']} layouts (seeded uniform sample); LAPACK's SVD and eigh take "
                   f"{100 * x['lapack_share']:.0f} % of the screen, {1e6 * x['lapack_s'] / x['layouts']:.0f} us "
                   f"per layout (alone they would allow {x['lapack_ceiling']:.0f} layouts/s)")
    ref = r.get("reference_loop_s")
    if ref:
        out.append(f"machine speed during the rates: a fixed Python loop took {ref['min']:.2f}-{ref['max']:.2f} s "
                   "(lower is faster); rates are the best of "
                   f"{len(r['rounds'])} round(s): " + "; ".join(
                       f"{x['two_finger']:.0f} / {x['three_finger_budget']:.0f} / {x['two_finger_numpy']:.0f} "
                       f"layouts/s, ratio {x['ratio_vs_pinocchio']:.1f} (loop {x['reference_loop_s']:.2f} s)"
                       for x in r["rounds"]))
    for x in r.get("range_samples", []):
        out.append(f"{x['space']}: range estimate on {x['layouts']} layouts with limits {RANGE_LIMITS}: marched "
                   + ", ".join(f"{n} {x['marched'][n]} (moving {x['moving'][n]})" for n in x["marched"])
                   + "; the others meet the primitive not even at first order (range 0, no march)")
    if r.get("numpy_slowdown"):
        out.append(f"the compiled kernels screen two_finger {r['numpy_slowdown']:.1f}x as fast as the numpy path "
                   "(HANDSEARCH_KERNELS=numpy), with the same floats")
    runs = r.get("enumerate_two_finger_runs_s")
    if runs:
        out.append("enumerate two_finger runs (s, best kept): --jobs 1 " + ", ".join(f"{x:.1f}" for x in runs["jobs1"])
                   + "; --jobs 2 " + ", ".join(f"{x:.1f}" for x in runs["jobs2"]))
    pin = r["pinocchio"]
    out.append(f"Pinocchio: {pin['rate']:.1f} layouts/s on {pin['layouts']} layouts of {pin['space']}; "
               f"figures equal on {pin['agree']}/{pin['checked']} converged layouts")
    for a in r["agreement"]:
        out.append(f"screen = judge on {a['agree']}/{a['checked']} checked of {a['sampled']} sampled ({a['space']})"
                   + (f"; {a['flagged']} differ on rows the screen flags ill_conditioned" if a.get("flagged") else "")
                   + (f"; e.g. {a['disagreeing'][0]}" if a["disagreeing"] else ""))
    return out


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("space", nargs="?", default=None,
                   help="only the screen rate of this design-space file (default: the whole table)")
    p.add_argument("--layouts", type=int, default=4096,
                   help="candidates sampled with SPACE, screened as one batch of distinct layouts (default 4096)")
    p.add_argument("--repeat", type=int, default=3, help="repetitions with SPACE, best kept (default 3)")
    p.add_argument("--quick", action="store_true",
                   help="the rates on the full samples in two rounds, limited enumerations, "
                        "a small judge sample (about a minute)")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    p.add_argument("--agree", type=int, default=None,
                   help="layouts per space compared with the judge (default 2000; 40 with --quick)")
    p.add_argument("--seed", type=int, default=0, help="seed of the samples (default 0)")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "bench", help="speed figures (screen, Pinocchio, enumerate, memory) with baselines",
        description="Measure the speed figures -- the screen's rates per core, the per-layout Pinocchio baseline, "
        "enumerate's wall times with 1 and 2 workers, peak memory -- beside their baselines and targets, and "
        "check that the screen agrees with the judge and with Pinocchio (exit 1 when not). With SPACE: only "
        "that space's screen rate.")
    _arguments(p)
    p.set_defaults(func=run)
    return p


_ONE_THREAD = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def run(args) -> int:
    bad = [f"--{k} must be >= 1, got {v}" for k, v in (("layouts", args.layouts), ("repeat", args.repeat),
                                                      ("agree", args.agree)) if v is not None and v < 1]
    if bad:  # before any work, and before a child process is started
        raise HandsearchError(bad[0])
    if any(os.environ.get(v) != "1" for v in _ONE_THREAD):
        # "per core" must mean one core: BLAS threads are fixed at import, so measure in a
        # child process whose BLAS runs single-threaded
        env = {**os.environ, **{v: "1" for v in _ONE_THREAD}}
        cmd = [sys.executable, "-m", "handsearch", "bench", "--seed", str(args.seed)]
        if args.space is not None:
            cmd += [args.space, "--layouts", str(args.layouts), "--repeat", str(args.repeat)]
        cmd += ["--quick"] if args.quick else []
        cmd += ["--json"] if args.json else []
        cmd += ["--agree", str(args.agree)] if args.agree is not None else []
        return subprocess.run(cmd, env=env, check=False).returncode
    if kernels.fallback_notice():
        print(kernels.fallback_notice(), file=sys.stderr)
    if args.space is not None:
        r = space_rate(args.space, args.layouts, args.repeat, args.seed)  # a bad file: one line, exit 2
        if args.json:
            print(json.dumps(r, indent=2))
        else:
            print(f"{r['space']}: {r['layouts']} layouts per batch (a seeded uniform sample), one core "
                  f"(BLAS single-threaded: {r['blas']}), screen kernels: {r['kernels_status']}")
            print(f"  screen with generic-configuration walk  {r['rate']:10.0f} layouts/s")
            print(f"  of which LAPACK (SVD, eigh)             {100 * r['lapack_share']:10.0f} %  "
                  f"({1e6 * r['lapack_s'] / r['layouts']:.0f} us per layout)")
            print(f"  peak RSS                                {r['peak_rss_mb']:10.0f} MB")
        return 0
    r = bench(args.quick, args.seed, args.agree)
    if args.json:
        print(json.dumps(r, indent=2, default=float))
    else:
        print("\n".join(_table(r)))
    return 0 if passed(r) else 1


def main(argv=None) -> int:
    from handsearch.cli.runner import standalone

    return standalone("handsearch bench", _arguments, run, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
