"""The compiled kernels give the numpy path's floats bit for bit, and ranks by pivoted QR
give the SVD rule's ranks."""

import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from handsearch.core import kernels, linalg
from handsearch.core.tolerances import RANK_TOL
from handsearch.design import layouts, screen
from handsearch.design.screen import _ranks
from handsearch.design.space import load_space

needs_kernels = pytest.mark.skipif(kernels.compiled() is None, reason=f"screen kernels: {kernels.status()}")


@pytest.fixture
def numpy_path(monkeypatch):
    """Run the numpy path (as ``HANDSEARCH_KERNELS=numpy`` would)."""
    monkeypatch.setattr(kernels, "_KERNELS", None)
    monkeypatch.setattr(kernels, "_STATUS", "numpy: forced by the test")


def test_status_says_which_path_runs():
    s = kernels.status()
    assert s == "compiled" or s.startswith("numpy: ")
    assert (kernels.compiled() is not None) == (s == "compiled")


def test_environment_forces_the_numpy_path(monkeypatch):
    monkeypatch.setattr(kernels, "_KERNELS", None)
    monkeypatch.setattr(kernels, "_STATUS", None)
    monkeypatch.setenv("HANDSEARCH_KERNELS", "numpy")
    assert kernels.compiled() is None
    assert kernels.status() == "numpy: HANDSEARCH_KERNELS=numpy"
    tw = np.zeros((1, 1, 1, 6))
    tw[..., 2] = 1.0
    _, g = kernels.limbs(tw, np.full((1, 1, 1), 0.2))
    assert np.allclose(g[0, 0, :2, :2], [[np.cos(0.2), -np.sin(0.2)], [np.sin(0.2), np.cos(0.2)]])


def _screens(space: str, n: int):
    cat = layouts.catalog(load_space(space))
    groups = layouts.sample_layouts(cat, n, 7)
    return cat, [np.unique(L, axis=0) for L in groups.values()]


SPACES = [("search_spaces/quickstart.yaml", 300), ("search_spaces/two_finger.yaml", 600),
          ("search_spaces/three_finger.yaml", 200)]


@needs_kernels
@pytest.mark.parametrize("space,n", SPACES)
def test_screen_is_bit_identical_with_and_without_kernels(space, n, monkeypatch):
    """Every array of the screen -- figures, the generic configuration's floats, the budget
    pick -- is the same with the compiled kernels as with the numpy path."""
    cat, groups = _screens(space, n)
    fast = [screen.screen(cat, L, seed=3) for L in groups]
    monkeypatch.setattr(kernels, "_KERNELS", None)
    monkeypatch.setattr(kernels, "_STATUS", "numpy: forced by the test")
    for L, a in zip(groups, fast):
        b = screen.screen(cat, L, seed=3)
        for name in a.__dataclass_fields__:
            x, y = getattr(a, name), getattr(b, name)
            assert (x is None and y is None) or np.array_equal(x, y), name


@needs_kernels
def test_kernels_on_every_branch_of_exp_and_log():
    """Angles from 1e-7 to beyond π/2 (both sides of the series switch at 1e-3), pure
    translations, zero twists."""
    rng = np.random.default_rng(11)
    tw = rng.standard_normal((120, 2, 4, 6))
    tw[:30, :, 2, :3] = 0.0
    tw[30:40, :, 3] = 0.0
    theta = rng.standard_normal((120, 2, 4)) * np.logspace(-7, 0.4, 120)[:, None, None]
    J, gl = kernels.limbs(tw, theta)
    J0, gl0 = kernels.limbs_numpy(tw, theta)
    assert np.array_equal(J, J0) and np.array_equal(gl, gl0)
    g = kernels.exp6_left_numpy(rng.standard_normal((120, 6)) * np.logspace(-7, 0, 120)[:, None],
                                np.broadcast_to(np.eye(4), (120, 4, 4)))
    assert np.array_equal(kernels.residual(gl, g), kernels.residual_numpy(gl, g))
    xi = rng.standard_normal((120, 6)) * np.logspace(-8, 0.3, 120)[:, None]
    assert np.array_equal(kernels.exp6_left(xi, g), kernels.exp6_left_numpy(xi, g))


def _hard_matrices(rng, B=400):
    """Products of random factors of every rank, scaled over six decades, plus noise at,
    around and far from the rank tolerance, and zero columns."""
    r, c = int(rng.integers(1, 13)), int(rng.integers(1, 22))
    k = int(rng.integers(0, min(r, c) + 1))
    M = rng.standard_normal((B, r, k)) @ rng.standard_normal((B, k, c)) * 10.0 ** rng.uniform(-3, 3, (B, 1, 1))
    M += rng.standard_normal(M.shape) * 10.0 ** rng.choice([-30, -16, -12, -9, -8, -7, -6.5, -6], (B, 1, 1))
    M[:, :, rng.random(c) < 0.2] = 0.0
    return M


@needs_kernels
def test_qr_ranks_equal_the_svd_rule():
    """Ranks, and the rows with a singular value within ``guard`` of the tolerance."""
    rng = np.random.default_rng(5)
    for _ in range(60):
        M = _hard_matrices(rng)
        assert np.array_equal(linalg.batch_rank(M), linalg._svd_rank(M))
        r, near = linalg.batch_rank(M, 1e3)
        r0, near0 = linalg._svd_rank_near(M, 1e3)
        assert np.array_equal(r, r0) and np.array_equal(near, near0)


@needs_kernels
def test_qr_ranks_leave_near_tolerance_decisions_to_the_svd():
    """A singular value within a factor 2 of the tolerance is never decided by the bounds."""
    rng = np.random.default_rng(6)
    U, _ = np.linalg.qr(rng.standard_normal((300, 6, 6)))
    V, _ = np.linalg.qr(rng.standard_normal((300, 6, 6)))
    s = np.array([1.0, 0.5, 0.2, 0.1, 0.0, 0.0])[None].repeat(300, 0)
    s[:, 4] = RANK_TOL * rng.uniform(0.6, 1.7, 300)
    M = U @ (s[:, :, None] * V)
    _, sure, clear = kernels.ranks(M, RANK_TOL)
    assert not sure.any() and not clear.any()
    assert np.array_equal(linalg.batch_rank(M), linalg._svd_rank(M))


def test_batch_rank_without_kernels(numpy_path):
    M = np.zeros((3, 4, 5))
    M[1, 0, 0] = 1.0
    M[2, :3, :3] = np.eye(3)
    assert linalg.batch_rank(M).tolist() == [0, 1, 3]
    assert kernels.ranks(M, RANK_TOL) is None


@pytest.mark.parametrize("m,kc", [(1, 4), (2, 6), (3, 7)])
def test_newton_step_is_the_pseudo_inverse_step_where_the_equations_are_consistent(m, kc):
    """On a residual in the range of the closure matrix -- dependent equations included --
    the step solves the equations with the least norm (what ``pinv`` gives), and the
    compiled kernel gives the numpy path's floats."""
    rng = np.random.default_rng(m)
    J = rng.standard_normal((300, m, kc, 6))
    J[:, :, -1] = 0.0  # padding
    if m > 1:
        J[::3, 1] = J[::3, 0]  # two limbs alike: dependent closure equations
    A = _ranks._closure(J)
    r = (A @ rng.standard_normal((300, m * kc + 6, 1)))[..., 0]
    dx = kernels.newton_step(J, r)
    At = np.swapaxes(A, 1, 2)
    ref = -(At @ (np.linalg.pinv(A @ At, rcond=1e-12, hermitian=True) @ r[..., None]))[..., 0]
    assert np.abs((A @ dx[..., None])[..., 0] + r).max() < 1e-10
    assert np.abs(dx - ref).max() < 1e-9
    assert np.array_equal(dx, kernels.newton_step_numpy(J, r))


@needs_kernels
def test_newton_steps_agree_on_ties_and_ranks_that_end_at_every_step():
    """Batches mixing full-rank rows with rows whose factorization stops early (a limb
    repeated, a direction lost to within the tolerance), and exact ties between pivots:
    the numpy path's permutation bookkeeping gives the compiled kernel's floats."""
    rng = np.random.default_rng(12)
    for m, kc in ((2, 5), (3, 4)):
        J = np.round(rng.standard_normal((600, m, kc, 6)), 1)  # short decimals: exact ties
        J[::4, 1] = J[::4, 0]
        J[1::4, :, :, 2] = 0.0
        J[2::4, 0, 0] *= 1e-7  # pivots near rcond
        r = rng.standard_normal((600, 6 * m))
        J[5::37, 0, 1, 1], J[6::41, -1, 2, 3], r[7::43, 0] = np.nan, np.inf, np.inf  # and garbage in
        with np.errstate(invalid="ignore"):
            assert np.array_equal(kernels.newton_step(J, r), kernels.newton_step_numpy(J, r), equal_nan=True)


def test_kernel_projection_is_the_orthogonal_projection():
    rng = np.random.default_rng(8)
    M = rng.standard_normal((400, 12, 21))
    M[::2, 3] = M[::2, 0] - M[::2, 1]  # dependent rows
    M[1::4, :, -2:] = 0.0
    z = rng.standard_normal((400, 21))
    p = kernels.kernel_projection(M, z, RANK_TOL)
    _, s, Vt = np.linalg.svd(M, full_matrices=True)
    ker = np.arange(21)[None] >= (s > RANK_TOL * np.maximum(1.0, s[:, :1])).sum(1)[:, None]
    ref = np.einsum("bjk,bj,bjl,bl->bk", Vt, ker.astype(float), Vt, z)
    assert np.abs(p - ref).max() < 1e-12
    assert np.array_equal(p, kernels.kernel_projection_numpy(M, z, RANK_TOL))


def test_row_basis_spans_the_rows():
    rng = np.random.default_rng(9)
    M = rng.standard_normal((300, 18, 27))
    M[::3, 5] = 2.0 * M[::3, 2]
    Q, rank = kernels.row_basis(M, RANK_TOL)
    assert np.array_equal(rank, linalg._svd_rank(M))
    eye = np.eye(18)[None]
    assert np.abs(Q @ np.swapaxes(Q, 1, 2) - eye * (np.arange(18) < rank[:, None])[:, None, :]).max() < 1e-12
    # every row of M lies in the span of Q
    assert np.abs(M - M @ np.swapaxes(Q, 1, 2) @ Q).max() < 1e-10
    Qn, rn = kernels.row_basis_numpy(M, RANK_TOL)
    assert np.array_equal(Q, Qn) and np.array_equal(rank, rn)


@needs_kernels
@pytest.mark.parametrize("space", ["search_spaces/two_finger.yaml", "search_spaces/three_finger.yaml"])
def test_fused_projection_gives_the_numpy_loops_floats(space):
    """The Newton projection in compiled stages (numpy's transcendental functions between
    them) against the numpy loop, on real twists from points where some rows converge at
    once, some late and some never (the last iteration's step, rows that stop stepping)."""
    cat, groups = _screens(space, 300)
    L = max(groups, key=len)
    ca = screen.choice_arrays(cat)
    tw, _, _ = screen.scaled_twists(cat, ca, L)
    B, m, kc, _ = tw.shape
    rng = np.random.default_rng(11)
    theta = rng.standard_normal((B, m * kc)) * np.logspace(-6, 0, B)[:, None]
    g = kernels.exp6_left_numpy(rng.standard_normal((B, 6)) * np.logspace(-7, -1, B)[:, None],
                                np.broadcast_to(np.eye(4), (B, 4, 4)).copy())
    mixed = False
    for iters in (1, 2, 3, 12):
        fast = kernels.project(tw, theta, g, iters, 1e-12)
        slow = kernels.project_numpy(tw, theta, g, iters, 1e-12)
        for a, b in zip(fast, slow):
            assert np.array_equal(a, b)
        mixed |= bool(fast[4].any() and not fast[4].all())  # some rows stopped, others still stepping
    assert mixed


@pytest.mark.parametrize("m,extra", [(1, 3), (2, None), (2, 6), (3, None), (3, 2)])
def test_coupling_its_ranks_and_kernel_one_matrix_at_a_time(m, extra):
    """Built a matrix at a time, the coupling, its ranks (with the near-tolerance guard)
    and its kernel projections are those of the stacked coupling matrices."""
    rng = np.random.default_rng(m)
    J = rng.standard_normal((500, m, 4, 6))
    J[::3, :, -1] = 0.0
    if m > 1:
        J[::4, 1, :2] = J[::4, 0, :2]  # limbs sharing directions
    J[::7] *= 1e-8  # ranks near the tolerance
    ext = None if extra is None else rng.standard_normal((500, 6, extra))
    M = kernels.coupling_numpy(J, ext)
    assert np.array_equal(kernels.coupling(J, ext), M)
    r, near = linalg.coupling_rank(J, ext, 1e3)
    r0, near0 = linalg.batch_rank(M, 1e3)
    assert np.array_equal(r, r0) and np.array_equal(near, near0)
    assert np.array_equal(linalg.coupling_rank(J, ext), linalg._svd_rank(M))
    if extra is None:
        z = rng.standard_normal((500, m * 4))
        assert np.array_equal(kernels.coupling_kernel_projection(J, z, RANK_TOL),
                              kernels.kernel_projection_numpy(M, z, RANK_TOL))


def test_coupling_rank_without_kernels(numpy_path):
    rng = np.random.default_rng(4)
    J = rng.standard_normal((50, 2, 3, 6))
    J[::2, 1] = J[::2, 0]
    assert np.array_equal(linalg.coupling_rank(J), linalg._svd_rank(kernels.coupling_numpy(J)))


def test_max_distance():
    rng = np.random.default_rng(5)
    P = rng.standard_normal((400, 9, 3)) * np.exp(rng.uniform(-6, 6, (400, 1, 1)))
    P[3, 2, 1] = np.nan
    d = kernels.max_distance(P)
    assert np.array_equal(d, kernels.max_distance_numpy(P), equal_nan=True)
    assert np.isnan(d[3]) and np.allclose(d[0], max(np.linalg.norm(a - b) for a in P[0] for b in P[0]))


# ------------------------------------------------------- the same floats under every BLAS kernel
#: OpenBLAS core types for x86-64 (a DYNAMIC_ARCH build maps each to one of its kernel sets:
#: scipy-openblas 0.3.31 runs Prescott's, Nehalem's, Sandybridge's, Haswell's (also for Zen)
#: or SkylakeX's); the screen's floats must not depend on which
CORETYPES = ("Prescott", "Nehalem", "Sandybridge", "Haswell", "Zen", "SkylakeX")
#: numpy's dispatched SIMD targets above AVX2 switched off: the vectorised sin, cos, … an
#: AVX2-only CPU runs
AVX2_ONLY = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"}


def _child(code: str, **env) -> str:
    """``python -c code`` with ``env`` (one BLAS thread); its stdout, or the test fails with its stderr."""
    full = {**os.environ, "OPENBLAS_NUM_THREADS": "1", **env}
    full.pop("HANDSEARCH_KERNELS", None)
    p = subprocess.run([sys.executable, "-c", code], env=full, capture_output=True, text=True, timeout=900,
                       check=False)
    assert p.returncode == 0, p.stderr[-2000:]
    return p.stdout


_STATUS_CODE = """
import json
from handsearch.core import kernels
from handsearch.bench.speed import blas
print(json.dumps({"status": kernels.status(), "blas": blas()}))
"""


@pytest.mark.parametrize("core", CORETYPES)
def test_the_kernels_run_under_every_blas_kernel(core):
    """``kernels.status()`` is ``compiled`` whichever kernels OpenBLAS runs: the compiled
    path agrees bit for bit with a numpy path that calls no BLAS."""
    pytest.importorskip("numba")
    got = json.loads(_child(_STATUS_CODE, OPENBLAS_CORETYPE=core))
    assert got["status"] == "compiled", (core, got)


def test_the_core_types_select_different_blas_kernels():
    """The test above is no test unless the core types really change OpenBLAS's kernels."""
    names = {json.loads(_child(_STATUS_CODE, OPENBLAS_CORETYPE=c))["blas"] for c in ("Sandybridge", "Haswell")}
    if not all("kernels" in n for n in names):
        pytest.skip(f"not an OpenBLAS that reports its kernels: {names}")
    assert len(names) == 2, names


_SCREEN_CODE = """
import sys
import numpy as np
from handsearch.design import layouts, ranking
from handsearch.design.screen import screen
from handsearch.design.screen._range_estimate import estimate
from handsearch.design.space import load_space
cat = layouts.catalog(load_space("search_spaces/two_finger.yaml"))
out = {}
for f, L in layouts.sample_layouts(cat, 2500, 5).items():
    L = np.unique(L, axis=0)
    r = screen(cat, L, seed=1)
    for name in r.__dataclass_fields__:
        if isinstance(getattr(r, name), np.ndarray):
            out[name] = getattr(r, name)
    ranking.screen_table(cat, L, r).to_parquet(sys.argv[1] + ".parquet")
    # the batched range estimate calls no BLAS either: the same floats under every kernel
    for c, v in estimate(cat, L[:400], ("lift", "twist"), met=r.primitives[:400]).items():
        out["est_" + c] = v
np.savez(sys.argv[1], **out)
"""

#: the screen's figures (its columns of a ranked table)
_FIGURES = ["object_dof", "controllable_dof", "uncontrollable_dof", "idle_dof", "n_actuators",
            "primitives_met", "primitives", "reference_singular", "dexterity", "ref_object_dof",
            "ref_uncontrollable_dof", "ref_idle_dof", "converged", "actuated"]


def test_figures_are_the_same_under_every_blas_kernel(tmp_path):
    """two_finger screened under OpenBLAS's SkylakeX and Haswell kernels, and as on an
    AVX2-only CPU (numpy's AVX-512 loops off too), in subprocesses: every figure column of
    the table is the same on every row not flagged ``ill_conditioned``; under another BLAS
    kernel alone, so is every float of the walk (it calls no BLAS).  Only the dexterity's
    eigensolver (LAPACK) rounds otherwise, below the table's six digits."""
    runs = {"skylakex": {"OPENBLAS_CORETYPE": "SkylakeX"}, "haswell": {"OPENBLAS_CORETYPE": "Haswell"},
            "avx2": {"OPENBLAS_CORETYPE": "Haswell", **AVX2_ONLY}}
    got = {}
    for name, env in runs.items():
        _child(_SCREEN_CODE.replace("sys.argv[1]", repr(str(tmp_path / name))), **env)
        got[name] = (np.load(tmp_path / f"{name}.npz"), pd.read_parquet(tmp_path / f"{name}.parquet"))
    ref, ref_df = got["skylakex"]
    ok = ~ref["ill_conditioned"]
    assert ok.mean() > 0.8 and len(ok) > 1000
    for name, (r, df) in got.items():
        assert np.array_equal(r["ill_conditioned"][ok], ref["ill_conditioned"][ok]), name
        for col in _FIGURES:
            assert df[col][ok].tolist() == ref_df[col][ok].tolist(), (name, col)
        # the dexterity's eigensolver (LAPACK) rounds otherwise: within the Gram route's
        # bound (ε over GRAM_FLOOR², relative), far below the table's six digits
        d = np.abs(r["dexterity"] - ref["dexterity"]) / np.maximum(ref["dexterity"], 1e-300)
        assert d.max() < 1e-9, name
    r = got["haswell"][0]
    for field in ref.files:
        if field != "dexterity":
            assert np.array_equal(r[field], ref[field]), field
