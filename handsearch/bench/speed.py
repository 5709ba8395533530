"""The speed table of ``handsearch bench``: screen rates and their baselines, in one run.

Rows (one core, BLAS single-threaded, unless a row says otherwise; the command line
re-runs itself in a child process whose BLAS runs single-threaded before it calls
:func:`bench`):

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
  disagreement fails the run (:func:`passed`), except on a row the screen itself flags
  ``ill_conditioned`` (a rank decision within 1000x of its tolerance: the screen says it
  cannot be sure there); those are counted and printed apart.

Examples
--------
>>> r = screen_rate("search_spaces/quickstart.yaml", layouts=64, repeat=1)
>>> sorted(r)
['lapack_ceiling', 'lapack_s', 'lapack_share', 'layouts', 'rate', 'space']
>>> 0 < r["lapack_share"] < 1
True
"""

from __future__ import annotations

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

__all__ = ["BASELINES", "RANGE_LIMITS", "RANGE_PRIMITIVES", "SPACES", "THREE", "TWO", "agreement", "bench", "blas",
           "passed", "pinocchio_rate", "range_rate", "reference_loop_s", "screen_rate", "space_rate"]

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
    "two_finger_ranges_layouts_per_s_per_core": (None, 1000),
    "three_finger_ranges_layouts_per_s_per_core": (None, 200),
}

#: the joint limits the range rates put on two_finger and three_finger (their files have none)
RANGE_LIMITS = "{R: [-90, 90], P: [-10, 10], U: [[-90, 90], [-90, 90]]}"
RANGE_PRIMITIVES = ("lift", "twist")  #: the two one-parameter primitives the range rates follow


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


def range_rate(space: str, layouts: int = 2048, repeat: int = 2, seed: int = 0) -> dict:
    """Best-of-``repeat`` rate of the screen's range estimate (lift and twist, both senses) in
    layouts/s, on a seeded sample of ``space`` with :data:`RANGE_LIMITS` on its joints: the
    time of :func:`handsearch.design.screen._range_estimate.estimate` as the screen calls it
    (rows that do not meet a primitive at first order are 0 without a march: ``marched`` says
    how many each primitive followed).

    >>> r = range_rate("search_spaces/quickstart.yaml", layouts=32, repeat=1)
    >>> sorted(r)
    ['layouts', 'marched', 'moving', 'rate', 'space']
    """
    from handsearch.design.screen._range_estimate import estimate
    from handsearch.design.space import loads

    text = Path(space).read_text(encoding="utf-8")
    sp = loads(text.replace("\nfinger:\n", f"\nfinger:\n  limits: {RANGE_LIMITS}\n", 1), source=space)
    cat = catalog(sp)
    L = _layouts(cat, layouts, seed)
    met = screen(cat, L, seed=seed, ranges=False).primitives
    estimate(cat, L[:32], RANGE_PRIMITIVES, met=met[:32])  # warm: choice arrays, limits, the kernels
    best, got = np.inf, {}
    for _ in range(repeat):
        t = time.perf_counter()
        got = estimate(cat, L, RANGE_PRIMITIVES, met=met)
        best = min(best, time.perf_counter() - t)
    idx = {p.name: k for k, p in enumerate(sp.primitives)}
    return {"space": space, "layouts": len(L), "rate": len(L) / best,
            "marched": {n: int(met[:, idx[n]].sum()) for n in RANGE_PRIMITIVES},
            "moving": {n: int((got[f"range_{n}"] > 0).sum()) for n in RANGE_PRIMITIVES}}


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
    out["ranges_two"] = range_rate(TWO, 2048, 2, seed)
    out["ranges_three"] = range_rate(THREE, 1024, 2, seed)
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
    rr2, rr3 = best("ranges_two"), best("ranges_three")
    out["two_finger_ranges_layouts_per_s_per_core"] = rr2["rate"]
    out["three_finger_ranges_layouts_per_s_per_core"] = rr3["rate"]
    out["range_samples"] = [rr2, rr3]
    top = max(rounds, key=lambda r: r["ratio"])
    pin = top["pinocchio"]
    out["pinocchio_layouts_per_s"] = pin["rate"]
    out["ratio_vs_pinocchio"] = top["ratio"]
    out["pinocchio_agrees"] = all(r["pinocchio"]["agree"] == r["pinocchio"]["checked"] for r in rounds)
    out["pinocchio"] = pin
    out["rounds"] = [{"reference_loop_s": r["reference_loop_s"], "two_finger": r["two"]["rate"],
                      "three_finger_budget": r["three"]["rate"], "two_finger_numpy": r["numpy"]["rate"],
                      "pinocchio": r["pinocchio"]["rate"], "ratio_vs_pinocchio": r["ratio"],
                      "two_finger_ranges": r["ranges_two"]["rate"], "three_finger_ranges": r["ranges_three"]["rate"]}
                     for r in rounds]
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


def space_rate(space: str, layouts: int = 4096, repeat: int = 3, seed: int = 0) -> dict:
    """What ``handsearch bench SPACE`` reports: one space's screen rate and the run's context.

    Parameters
    ----------
    space : str
        Design-space file.
    layouts, repeat, seed
        As :func:`screen_rate`.

    Returns
    -------
    dict
        :func:`screen_rate`'s figures, then ``peak_rss_mb``, ``kernels``,
        ``kernels_status`` and ``blas``.
    """
    r = screen_rate(space, layouts, repeat, seed)
    r["peak_rss_mb"] = _peak_rss_mb()
    r["kernels"], r["kernels_status"], r["blas"] = kernels.path(), kernels.status(), blas()
    return r


def passed(r: dict) -> bool:
    """Whether a :func:`bench` run found nothing wrong: the screen agrees with the judge (rows
    it flags ``ill_conditioned`` aside) and with Pinocchio, and every enumeration ran.

    >>> passed({"screening_agrees_with_full_engine": True, "pinocchio_agrees": True, "enumerate_ok": False})
    False
    """
    return bool(r["screening_agrees_with_full_engine"] and r["pinocchio_agrees"] and r["enumerate_ok"])
