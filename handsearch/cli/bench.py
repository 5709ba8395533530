"""``handsearch bench``: the speed figures of issue 9 in one run, beside their baselines.

Rows (one core, BLAS single-threaded, unless a row says otherwise):

* two-finger screen at generic configurations, layouts/s;
* three-finger screen with budget actuation, layouts/s;
* a per-layout Pinocchio evaluation of the same figures (each layout built as a
  Pinocchio model with 3-D point constraints, ranks of its constraint Jacobian at the
  screen's reference and generic configurations), layouts/s, and the screen's ratio;
* ``enumerate two_finger`` wall time with ``--jobs 2`` and its speed-up over ``--jobs 1``
  (best of two alternating runs each; ``--quick``: one, ``--limit 2048``),
  ``enumerate three_finger`` wall time (2 cores; not in ``--quick``);
* peak resident memory of the whole run (the bench and every enumeration it ran);
* the share of each screen spent in LAPACK (numpy's SVD and symmetric eigensolver:
  dexterity, budget factorizations, the ranks pivoted QR leaves undecided), from
  a profile of one more run: the tables depend on their rounding, so while they stay byte
  for byte the same, ``layouts / LAPACK seconds`` bounds the rate;
* agreement: on a seeded random sample of every space, the screen's DOF figures equal
  the numeric judge's wherever the screen converged and the judge reached a regular
  point; and the screen's figures equal Pinocchio's on the layouts it timed.  Any
  disagreement makes the command exit 1, except on a row the screen itself flags
  ``ill_conditioned`` (a rank decision within 1000x of its tolerance: the screen says it
  cannot be sure there); those are counted and printed apart.

``python -m handsearch.cli.bench`` works without the CLI.

Examples
--------
>>> r = screen_rate("search_spaces/quickstart.yaml", layouts=64, repeat=1)
>>> sorted(r)
['lapack_ceiling', 'lapack_s', 'lapack_share', 'layouts', 'rate', 'space']
>>> 0 < r["lapack_share"] < 1
True
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from handsearch.core import kernels
from handsearch.design.layouts import build_hand, catalog, joint_names, layout_key, sample_layouts
from handsearch.design.screen import choice_arrays, screen
from handsearch.design.space import load_space
from handsearch.engine import numeric
from handsearch.errors import HandsearchError

__all__ = ["BASELINES", "add_parser", "agreement", "main", "pinocchio_rate", "reference_loop_s", "run", "screen_rate"]

TWO = "search_spaces/two_finger.yaml"
THREE = "search_spaces/three_finger.yaml"
SPACES = (TWO, "search_spaces/quickstart.yaml", THREE)

#: the figures before issue 17 (``"now"``: fddce7e on a CPU whose OpenBLAS runs its Haswell
#: kernels, where the screen fell back to the numpy path) and its targets (rates in
#: layouts/s, times in s, memory in MB)
BASELINES = {
    "three_finger_budget_layouts_per_s_per_core": (1027, 3500),
    "two_finger_layouts_per_s_per_core": (1326, 12000),
    "enumerate_two_finger_jobs2_s": (None, 15),
    "enumerate_three_finger_jobs2_s": (None, 30),
    "peak_rss_mb": (None, 1500),
    "speedup_jobs2_over_jobs1": (None, 1.7),
    "ratio_vs_pinocchio": (1.18, 10),
    "two_finger_numpy_layouts_per_s_per_core": (1326, 2000),
}


def _layouts(cat, n: int, seed: int, fingers: int | None = None) -> np.ndarray:
    """A seeded uniform sample of ``n`` candidates as distinct layouts (orbit representatives).

    Uniform over the whole space, exhaustive or sampled: the first layouts of an
    exhaustive space are its simplest (fewest joints) and screen faster than the space as a
    whole (two_finger: 5,300 against 3,900 layouts/s), so they would overstate the rate.
    """
    groups = sample_layouts(cat, n, seed)
    L = groups[fingers] if fingers in groups else max(groups.values(), key=len)
    return np.unique(L, axis=0)


def screen_rate(space: str, layouts: int = 4096, repeat: int = 3, seed: int = 0) -> dict:
    """Best-of-``repeat`` screen rate (generic configurations) in layouts/s."""
    cat = catalog(load_space(space))
    L = _layouts(cat, layouts, seed)
    screen(cat, L[: min(64, len(L))], seed=seed)  # warm caches (choice arrays, the kernels' first calls)
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        screen(cat, L, seed=seed)
        best = min(best, time.perf_counter() - t)
    lapack = _lapack_seconds(lambda: screen(cat, L, seed=seed))
    return {"space": space, "layouts": len(L), "rate": len(L) / best, "lapack_s": lapack,
            "lapack_share": lapack / best, "lapack_ceiling": len(L) / lapack if lapack else None}


def _numpy_rate(space: str, layouts: int, seed: int) -> dict:
    """:func:`screen_rate` on the numpy path (``HANDSEARCH_KERNELS=numpy``, a child process:
    the path is chosen once per process)."""
    env = {**os.environ, "HANDSEARCH_KERNELS": "numpy"}
    cmd = [sys.executable, "-m", "handsearch", "bench", space, "--layouts", str(layouts), "--repeat", "2",
           "--seed", str(seed), "--json"]
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if p.returncode:
        raise HandsearchError(f"bench {space} on the numpy path failed: {p.stderr.strip().splitlines()[-1:]}")
    return json.loads(p.stdout)


def _lapack_seconds(fn) -> float:
    """Seconds ``fn()`` spends in numpy's SVD and symmetric eigensolver (LAPACK), from a
    profile: the screen's Newton steps (``pinv`` of the Gram matrix), kernel directions,
    dexterity and budget factorizations, whose rounding its tables depend on."""
    import cProfile
    import pstats

    prof = cProfile.Profile()
    prof.runcall(fn)
    stats = pstats.Stats(prof).stats  # (file, line, name) -> (cc, nc, tottime, cumtime, callers)
    return sum(v[2] for (f, _, name), v in stats.items()
               if name in ("svd", "eigh") and f.replace("\\", "/").endswith("numpy/linalg/_linalg.py"))


def _joint_values(cat, ca, row, theta, scale) -> dict:
    """Coordinate name → value (palm units) of a screened layout's joints."""
    out = {}
    kc = ca.kc
    for i, c in enumerate(row):
        names = joint_names(cat, row)[i]
        for j, nm in enumerate(names):
            v = float(theta[i * kc + j])
            out[nm] = v if ca.rot[c, j] else v * scale
    return out


def _pin_figures(ph, q, locked_idx, rtol) -> tuple[int, int, int]:
    """(config, object, uncontrollable) DOF from Pinocchio's constraint Jacobian at ``q``."""
    from handsearch.engine.pinocchio_bridge import constraint_jacobian, object_jacobian

    C = constraint_jacobian(ph, q)
    Jo = object_jacobian(ph, q)

    def null(A):
        _, s, Vt = np.linalg.svd(A, full_matrices=True)
        r = int((s > rtol * max(1.0, s[0] if s.size else 0.0)).sum())
        return Vt[r:].T

    def rank(M):
        if M.size == 0:
            return 0
        s = np.linalg.svd(M, compute_uv=False)
        return int((s > rtol * max(1.0, s[0])).sum())

    K = null(C)
    S = np.zeros((len(locked_idx), C.shape[1]))
    S[np.arange(len(locked_idx)), locked_idx] = 1.0
    KL = null(np.vstack([C, S]))
    return K.shape[1], rank(Jo @ K), rank(Jo @ KL)


def pinocchio_rate(space: str = TWO, layouts: int = 200, seed: int = 0, repeat: int = 3) -> dict:
    """Per-layout Pinocchio figures at the screen's reference and generic configurations.

    Returns the rate (layouts/s, model building included: what a user would write; best of
    ``repeat`` runs after a warm-up, as :func:`screen_rate`), the screen's rate on the same
    layouts, and how many layouts both give the same figures.
    """
    from handsearch.engine.pinocchio_bridge import RANK_RTOL, build_pinocchio, configuration

    cat = catalog(load_space(space))
    ca = choice_arrays(cat)
    L = _layouts(cat, layouts, seed)
    screen(cat, L[:64], seed=seed)
    t = time.perf_counter()
    r = screen(cat, L, seed=seed)
    t_screen = time.perf_counter() - t
    hands = [build_hand(cat, row, actuated=r.actuated_names(cat, L, b)) for b, row in enumerate(L)]

    def run():
        agree = checked = 0
        for b, (row, hand) in enumerate(zip(L, hands)):
            ph = build_pinocchio(hand)
            locked = [ph.coordinates[a] for a in hand.actuated]
            g = r.g[b].copy()
            g[:3, 3] *= r.scale[b]
            q_gen = configuration(ph, _joint_values(cat, ca, row, r.theta[b], r.scale[b]), g)
            ref = _pin_figures(ph, ph.q0(), locked, RANK_RTOL)
            gen = _pin_figures(ph, q_gen, locked, RANK_RTOL)
            if r.converged[b]:
                checked += 1
                agree += (ref[1:] == (r.ref_object_dof[b], r.ref_uncontrollable_dof[b])
                          and gen[1:] == (r.object_dof[b], r.uncontrollable_dof[b]))
        return agree, checked

    # warmed up and best of ``repeat``, as the screen's rate: Pinocchio's import and first
    # model are not the baseline's cost per layout
    build_pinocchio(hands[0])
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        agree, checked = run()
        best = min(best, time.perf_counter() - t)
    return {"space": space, "layouts": len(L), "rate": len(L) / best, "screen_rate": len(L) / t_screen,
            "checked": checked, "agree": agree, "repeat": repeat}


def agreement(space: str, n: int, seed: int = 1) -> dict:
    """Screen versus numeric judge DOF figures on ``n`` seeded random layouts of a space.

    Compared where the screen converged and the judge reached a regular point of the
    closure manifold (elsewhere both give upper bounds only).
    """
    cat = catalog(load_space(space))
    groups = sample_layouts(cat, n, seed)
    checked = agree = flagged = 0
    bad = []
    for L in groups.values():
        r = screen(cat, L, seed=seed)
        for b, row in enumerate(L):
            hand = build_hand(cat, row, actuated=r.actuated_names(cat, L, b))
            F = numeric.figures(hand)
            if not (r.converged[b] and any(F.regular)):
                continue
            checked += 1
            if (r.object_dof[b], r.uncontrollable_dof[b]) == (F.object_dof, F.uncontrollable_dof):
                agree += 1
            elif r.ill_conditioned[b]:  # the screen flagged its own figure as uncertain
                flagged += 1
            elif len(bad) < 5:
                bad.append(layout_key(cat, row))
    return {"space": space, "sampled": n, "checked": checked, "agree": agree, "flagged": flagged,
            "disagreeing": bad}


def _enumerate(space: str, jobs: int, limit: int | None) -> dict:
    """Wall time of ``handsearch enumerate`` in a child process (its own output folder)."""
    with tempfile.TemporaryDirectory(prefix="hs-bench-") as tmp:
        cmd = [sys.executable, "-m", "handsearch", "enumerate", space, "--out", str(Path(tmp) / "out"),
               "--jobs", str(jobs), "--no-progress"]
        if limit is not None:
            cmd += ["--limit", str(limit)]
        t = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - t
    return {"space": space, "jobs": jobs, "limit": limit, "wall_s": wall, "returncode": p.returncode,
            "stderr": p.stderr.strip().splitlines()[-1:] if p.returncode else []}


def _machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    return f"{model}, {os.cpu_count()} cores, Python {platform.python_version()}, load average {load}"


def blas() -> str:
    """numpy's BLAS and, for OpenBLAS, the kernels it runs here (``OPENBLAS_CORETYPE``
    chooses them: the screen's floats must not depend on it)."""
    import ctypes
    import glob

    try:
        cfg = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        name = f"{cfg.get('name', '?')} {cfg.get('version', '')}".strip()
    except Exception:  # noqa: BLE001 - an older numpy: the name is enough
        name = "unknown BLAS"
    libs = glob.glob(str(Path(np.__file__).parent.parent / "numpy.libs" / "libscipy_openblas*.so*"))
    for lib in libs:
        try:
            dll = ctypes.CDLL(lib)
            fn = next(getattr(dll, f) for f in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename",
                                                 "openblas_get_corename") if hasattr(dll, f))
        except (OSError, StopIteration):
            continue
        fn.restype = ctypes.c_char_p
        return f"{name}, {fn().decode()} kernels"
    return name


def _peak_rss_mb() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(own, kids) / 1024.0  # Linux: kilobytes


def reference_loop_s() -> float:
    """Seconds of a fixed pure-Python loop (best of 2): how fast this machine runs right now.

    A shared machine's speed drifts, by up to 2x over an hour here; the bench prints this
    beside its figures so that a reader can tell a slow spell from slow code."""
    best = np.inf
    for _ in range(2):
        t = time.perf_counter()
        s = 0
        for i in range(3_000_000):
            s += i * i
        best = min(best, time.perf_counter() - t)
    return best


def _round(seed: int, npin: int, quick: bool) -> dict:
    """One round of the rates: the screens (best of 3 and 2 runs), the numpy path, the
    Pinocchio baseline, and the machine's speed, measured back to back."""
    out = {"reference_loop_s": reference_loop_s()}
    out["two"] = screen_rate(TWO, 4096, 3, seed)
    out["three"] = screen_rate(THREE, 2048, 2, seed)
    out["numpy"] = _numpy_rate(TWO, 4096, seed)
    out["pinocchio"] = pinocchio_rate(TWO, npin, seed, 2 if quick else 3)
    out["ratio"] = out["two"]["rate"] / out["pinocchio"]["rate"]
    return out


def bench(quick: bool = False, seed: int = 0, agree: int | None = None) -> dict:
    """Every figure of the table (see the module docstring) as one dict.

    The rates are taken in rounds spread over the run (two with ``--quick``: before and
    after its enumerations; three otherwise: before, between and after them), each figure the best of its
    rounds (as each rate is the best of several runs), every round's kept beside it; the
    Pinocchio ratio is that of one round's two rates.  ``--quick`` times the screen on the
    same samples as the full run (a smaller batch screens slower per layout: its fixed costs
    weigh more), so its rates are the full run's."""
    npin = 50 if quick else 200
    agree = (20 if quick else 2000) if agree is None else agree
    out: dict = {"machine": _machine(), "blas": blas(), "quick": quick, "kernels": kernels.path(),
                 "kernels_status": kernels.status()}
    limit = 2048 if quick else None
    rounds = [_round(seed, npin, quick)]
    # enumerate: best of two alternating runs each (one in --quick): a wall time of a few
    # seconds on a shared machine varies by a tenth from run to run
    tries = []
    for _ in range(1 if quick else 2):
        tries.append((_enumerate(TWO, 1, limit), _enumerate(TWO, 2, limit)))
        rounds.append(_round(seed, npin, quick))
    best = lambda key: max((r[key] for r in rounds), key=lambda x: x["rate"])
    r2, r3, rn = best("two"), best("three"), best("numpy")
    out["two_finger_layouts_per_s_per_core"] = r2["rate"]
    out["three_finger_budget_layouts_per_s_per_core"] = r3["rate"]
    out["screen_samples"] = [r2, r3]
    out["two_finger_numpy_layouts_per_s_per_core"] = rn["rate"]
    out["numpy_slowdown"] = r2["rate"] / rn["rate"]
    top = max(rounds, key=lambda r: r["ratio"])
    pin = top["pinocchio"]
    out["pinocchio_layouts_per_s"] = pin["rate"]
    out["ratio_vs_pinocchio"] = top["ratio"]
    out["pinocchio_agrees"] = all(r["pinocchio"]["agree"] == r["pinocchio"]["checked"] for r in rounds)
    out["pinocchio"] = pin
    out["rounds"] = [{"reference_loop_s": r["reference_loop_s"], "two_finger": r["two"]["rate"],
                      "three_finger_budget": r["three"]["rate"], "two_finger_numpy": r["numpy"]["rate"],
                      "pinocchio": r["pinocchio"]["rate"], "ratio_vs_pinocchio": r["ratio"]} for r in rounds]
    e1 = min((t[0] for t in tries), key=lambda e: e["wall_s"])
    e2 = min((t[1] for t in tries), key=lambda e: e["wall_s"])
    out["enumerate_two_finger_jobs2_s"] = e2["wall_s"]
    out["enumerate_two_finger_jobs1_s"] = e1["wall_s"]
    out["enumerate_two_finger_runs_s"] = {"jobs1": [t[0]["wall_s"] for t in tries],
                                          "jobs2": [t[1]["wall_s"] for t in tries]}
    out["speedup_jobs2_over_jobs1"] = e1["wall_s"] / e2["wall_s"]
    out["enumerate_limit"] = limit
    runs = [e for t in tries for e in t]
    if not quick:
        e3 = _enumerate(THREE, 2, None)
        out["enumerate_three_finger_jobs2_s"] = e3["wall_s"]
        runs.append(e3)
    out["enumerate_ok"] = all(e["returncode"] == 0 for e in runs)
    ag = [agreement(s, agree, seed + 1) for s in SPACES]
    out["agreement"] = ag
    out["screening_agrees_with_full_engine"] = all(a["agree"] + a["flagged"] == a["checked"] for a in ag)
    out["peak_rss_mb"] = _peak_rss_mb()
    loops = [r["reference_loop_s"] for r in out["rounds"]]
    out["reference_loop_s"] = {"min": min(loops), "max": max(loops)}
    return out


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
                   help="the rates on the full samples in two rounds, limited enumerations, a small judge sample (about a minute)")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    p.add_argument("--agree", type=int, default=None,
                   help="layouts per space compared with the judge (default 2000; 40 with --quick)")
    p.add_argument("--seed", type=int, default=0, help="seed of the samples (default 0)")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("bench", help="speed figures (screen, Pinocchio, enumerate, memory) with baselines")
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
        load_space(args.space)  # bad input: one line and exit 2, before any work
        r = screen_rate(args.space, args.layouts, args.repeat, args.seed)
        r["peak_rss_mb"] = _peak_rss_mb()
        r["kernels"], r["kernels_status"], r["blas"] = kernels.path(), kernels.status(), blas()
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
    ok = r["screening_agrees_with_full_engine"] and r["pinocchio_agrees"] and r["enumerate_ok"]
    return 0 if ok else 1


def main(argv=None) -> int:
    from handsearch.cli.runner import standalone

    return standalone("handsearch bench", _arguments, run, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
