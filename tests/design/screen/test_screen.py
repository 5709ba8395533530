"""The batched screen agrees with the numeric engine (the judge)."""

import numpy as np
import pytest

from handsearch.core import batched, linalg, screws
from handsearch.design import layouts, screen
from handsearch.design.screen import _arrays, _budget, _primitives, _ranks
from handsearch.design.space import load_space
from handsearch.engine import numeric


def _sample(space, n, seed=0, chunk=1):
    cat = layouts.catalog(load_space(space))
    L = layouts.chunk_layouts(cat, layouts.chunks(cat, 2048)[chunk])
    L = L[layouts.canonical_mask(cat, L)]
    idx = np.random.default_rng(seed).choice(len(L), min(n, len(L)), replace=False)
    return cat, L[np.sort(idx)]


@pytest.mark.parametrize("space,chunk", [("search_spaces/two_finger.yaml", 5), ("search_spaces/quickstart.yaml", 0)])
def test_reference_figures_equal_numeric(space, chunk):
    cat, L = _sample(space, 40, chunk=chunk)
    r = screen.screen(cat, L)
    for b, row in enumerate(L):
        hand = layouts.build_hand(cat, row, actuated=r.actuated_names(cat, L, b))
        m = numeric.build(hand)
        f = numeric.figures_at(m, numeric.reference_config(m))
        assert (r.ref_object_dof[b], r.ref_idle_dof[b], r.ref_uncontrollable_dof[b]) == (
            f.object_dof, f.idle_dof, f.uncontrollable_dof), layouts.layout_key(cat, row)


def test_generic_figures_equal_numeric():
    cat, L = _sample("search_spaces/two_finger.yaml", 30, seed=2, chunk=11)
    r = screen.screen(cat, L, seed=0)
    assert r.converged.all()
    for b, row in enumerate(L):
        hand = layouts.build_hand(cat, row)
        F = numeric.figures(hand)
        got = (r.object_dof[b], r.idle_dof[b], r.uncontrollable_dof[b], bool(r.reference_singular[b]))
        assert got == (F.object_dof, F.idle_dof, F.uncontrollable_dof,
                       F.reference_singular), layouts.layout_key(cat, row)


def test_paper_hands():
    for name, dof, unc in [("paper_2F-2RR", 4, 1), ("paper_3F-3RR", 3, 0), ("paper_3F-2UR1RR", 5, 0)]:
        cat = layouts.catalog(load_space(f"search_spaces/{name}.yaml"))
        L = np.array(list(layouts.iter_layouts(cat)))
        r = screen.screen(cat, L)
        assert (r.object_dof[0], r.uncontrollable_dof[0]) == (dof, unc), name


def test_batched_exp_log_match_screws():
    rng = np.random.default_rng(0)
    xi = rng.standard_normal((50, 6)) * 0.7
    xi[:5, :3] *= 1e-6
    g = batched.exp6_batch(xi)
    for k in range(50):
        assert np.allclose(g[k], screws.exp6(xi[k]), atol=1e-12)
        assert np.allclose(batched.log6_batch(g[k][None])[0], screws.log6(g[k]), atol=1e-9)


def _entrywise_mm(A, B):
    """``A @ B`` entry by entry, each sum in index order (the order the screen defines:
    no BLAS, whose order depends on the CPU)."""
    C = np.empty(np.broadcast_shapes(A.shape[:-2], B.shape[:-2]) + (A.shape[-2], B.shape[-1]))
    for i in range(A.shape[-2]):
        for j in range(B.shape[-1]):
            s = A[..., i, 0] * B[..., 0, j]
            for k in range(1, A.shape[-1]):
                s = s + A[..., i, k] * B[..., k, j]
            C[..., i, j] = s
    return C


def _cross_adjoint(g, xi):
    """``Ad(g) ξ`` as first written (np.cross, concatenate): the kernels must give its bits."""
    R, p = g[..., :3, :3], g[..., :3, 3]
    w = _entrywise_mm(R, xi[..., :3, None])[..., 0]
    return np.concatenate([w, np.cross(p, w) + _entrywise_mm(R, xi[..., 3:, None])[..., 0]], -1)


def _stack_hat(w):
    z = np.zeros(w.shape[:-1])
    return np.stack([np.stack([z, -w[..., 2], w[..., 1]], -1), np.stack([w[..., 2], z, -w[..., 0]], -1),
                     np.stack([-w[..., 1], w[..., 0], z], -1)], -2)


def test_batched_kernels_bit_identical_to_plain_numpy():
    """The fewer-call kernels do the same floating-point operations as the plain ones:
    the screen's walk (and so its figures) depends on their last bits."""
    rng = np.random.default_rng(3)
    tw = rng.standard_normal((40, 3, 5, 6))
    tw[:, :, -1] = 0.0  # padding columns
    tw[:4, :, 1, :3] = 0.0  # translations
    theta = rng.standard_normal((40, 3, 5)) * 0.4
    J, g = _ranks._limbs(tw, theta)
    E = batched.exp6_batch(tw * theta[..., None])
    g_ref = np.broadcast_to(np.eye(4), (40, 3, 4, 4)).copy()
    J_ref = np.empty_like(tw)
    for j in range(5):
        J_ref[:, :, j] = _cross_adjoint(g_ref, tw[:, :, j])
        g_ref = _entrywise_mm(g_ref, E[:, :, j])
    assert np.array_equal(J, J_ref) and np.array_equal(g, g_ref)
    w = rng.standard_normal((7, 4, 3))
    assert np.array_equal(batched._hat(w), _stack_hat(w))
    h = rng.standard_normal((9, 4, 4))
    assert np.array_equal(batched.adjoint_apply_batch(h, tw[:9, 0, 0]), _cross_adjoint(h, tw[:9, 0, 0]))


def test_primitive_tests_by_key_equal_row_by_row():
    """Tangent tests factorised once per (choice, scale, primitive) give every row's answer."""
    cat, L = _sample("search_spaces/two_finger.yaml", 300, seed=4, chunk=7)
    ca = screen.choice_arrays(cat)
    tw, scale, _ = screen.scaled_twists(cat, ca, L)
    rJ = linalg.batch_rank(np.swapaxes(tw, -1, -2))
    F = tw * (~ca.actuated[L])[..., None]
    rF = linalg.batch_rank(np.swapaxes(F, -1, -2))
    keyed = _primitives._first_order_primitives(ca, scale, tw, rJ, F, rF, L)
    plain = _primitives._first_order_primitives(ca, scale, tw, rJ, F, rF)
    # every row, every limb, every primitive (the tests as first written)
    B, m = L.shape
    npr = len(ca.prim_basis)
    P = np.zeros((npr, 6, 6))
    rP = np.array([linalg.batch_rank(b[None])[0] if len(b) else 0 for b in ca.prim_basis])
    for k, b in enumerate(ca.prim_basis):
        P[k, : len(b)] = b
    Ps = np.broadcast_to(P, (B, npr, 6, 6)).copy()
    Ps[..., 3:] /= scale[:, None, None, None]
    stacked = np.concatenate([np.broadcast_to(Ps[:, :, None], (B, npr, m, 6, 6)),
                              np.broadcast_to(tw[:, None], (B, npr, m) + tw.shape[2:])], 3)
    tangent = (linalg.batch_rank(stacked) == rJ[:, None, :]).all(-1)
    ext = np.swapaxes(Ps.reshape(B * npr, 6, 6), -1, -2)
    ov = _ranks._intersection(np.repeat(F, npr, 0), np.repeat(rF, npr, 0), ext, np.tile(rP, B)).reshape(B, npr)
    every = tangent & (ov == 0) & (rP > 0)[None, :]
    assert keyed.any() and not keyed.all()
    assert np.array_equal(keyed, every) and np.array_equal(plain, every)


def test_dexterity_range_and_rank():
    cat, L = _sample("search_spaces/two_finger.yaml", 200, chunk=3)
    r = screen.screen(cat, L, perturb=False)
    assert ((r.dexterity >= 0) & (r.dexterity <= 1)).all()
    M = np.random.default_rng(1).standard_normal((10, 6, 4))
    assert (linalg.batch_rank(M) == 4).all()


def test_budget_actuation_matches_actuator_sets():
    """With an actuator budget the screen picks, per layout, the smallest subset with the
    fewest uncontrollable DOF: the same optimum ``analysis.actuator_sets`` finds by
    locking every subset in the numeric engine."""
    import numpy as np

    from handsearch.analysis.actuators import actuator_sets
    from handsearch.design import layouts
    from handsearch.design.screen import screen
    from handsearch.design.space import loads

    sp = loads(
        """
name: budget
fingers: 2
palm: {bases: {pattern: opposed, radius: 30}}
finger: {topologies: [RR, UR], axes: [tangential, normal], length: 40, contact: {type: point, radius: 15, height: 60}}
actuation: {policy: budget, max: 3}
""",
        "budget.yaml",
    )
    cat = layouts.catalog(sp)
    L = np.array(list(layouts.iter_layouts(cat))[:12])
    res = screen(cat, L, seed=0)
    for b in range(len(L)):
        chosen = res.actuated_names(cat, L, b)
        hand = layouts.build_hand(cat, L[b], actuated=chosen)
        best = None
        for k in range(min(3, len(hand.actuable)) + 1):
            rep = actuator_sets(hand, k)
            dofs = [0] * len(rep.rigid) + [d["uncontrollable_dof"] for d in rep.not_rigid]
            if best is None or min(dofs) < best[0]:
                best = (min(dofs), k)
        assert len(chosen) <= 3
        assert int(res.uncontrollable_dof[b]) == best[0], (chosen, best)
        assert len(chosen) == best[1], (chosen, best)


def test_every_joint_and_contact_type_agrees_with_numeric():
    """H, C, S joints and sliding, soft, rigid contacts: the screen's reference and generic
    figures are the numeric engine's."""
    from handsearch.design.space import loads

    sp = loads(
        """
name: kinds
fingers: 2
palm: {bases: {pattern: opposed, radius: 30}}
finger:
  topologies: [RH, CR, SR, PU]
  axes: [tangential, normal]
  length: 40
  pitch: 10
  contact: {type: [sliding, soft, rigid], radius: 15, height: 60}
""",
        "kinds.yaml",
    )
    cat = layouts.catalog(sp)
    ca = screen.choice_arrays(cat)
    for c, d in enumerate(cat.designs):  # the cached twists are the spec's, bit for bit
        f = d.finger(1)
        tw = ca.tw[c][ca.valid[c]]
        assert np.array_equal(tw, f.limb_twists()) and ca.names[c] == f.coordinates
    L = np.array(list(layouts.iter_layouts(cat)))
    L = L[np.random.default_rng(1).choice(len(L), min(40, len(L)), replace=False)]
    r = screen.screen(cat, L, seed=0)
    checked = 0
    for b, row in enumerate(L):
        hand = layouts.build_hand(cat, row, actuated=r.actuated_names(cat, L, b))
        m = numeric.build(hand)
        f = numeric.figures_at(m, numeric.reference_config(m))
        key = layouts.layout_key(cat, row)
        assert (r.ref_object_dof[b], r.ref_idle_dof[b], r.ref_uncontrollable_dof[b]) == (
            f.object_dof, f.idle_dof, f.uncontrollable_dof), key
        F = numeric.figures(hand)
        if r.converged[b] and any(F.regular):
            # where the judge reaches regular points of the closure manifold; on shaky or
            # branched structures (every sample singular) both engines give upper bounds only
            assert (r.object_dof[b], r.uncontrollable_dof[b]) == (F.object_dof, F.uncontrollable_dof), key
            checked += 1
    assert checked >= len(L) // 2


_BUDGET3 = """
name: budget3
fingers: 3
palm: {bases: {pattern: circle, radius: 30, count: 6}}
finger:
  topologies: [RR, UR, RRR, PRR, URR, RRRR]
  axes: [x, z, radial, tangential, parallel]
  length: 40
  contact: {type: [point, soft], radius: 15, height: 60}
object: {reference: [0, 0, 60]}
actuation: {policy: budget, max: 4}
"""


def _budget_jacobians(n, seed, spread):
    """Limb Jacobians of ``n`` random three-finger layouts at random joint values."""
    from handsearch.design.space import loads

    cat = layouts.catalog(loads(_BUDGET3, "budget3.yaml"))
    ca = screen.choice_arrays(cat)
    L = layouts.sample_layouts(cat, n, seed)[3]
    tw = ca.tw[L].copy()
    scale = _arrays._scale(ca, L, np.array([0.0, 0.0, 60.0]))
    tw[..., 3:] = np.where(ca.rot[L][..., None], tw[..., 3:] / scale[:, None, None, None], tw[..., 3:])
    theta = np.random.default_rng(seed).standard_normal(L.shape + (ca.kc,)) * spread * ca.valid[L]
    J, _ = _ranks._limbs(tw, theta)
    return J, ca.actuable[L]


@pytest.mark.parametrize("seed,spread", [
    (2, 0.3), pytest.param(1, 0.0, marks=pytest.mark.slow), pytest.param(3, 1.0, marks=pytest.mark.slow)])
def test_budget_factorization_matches_exhaustive(seed, spread):
    """The one-factorization budget pick is the exhaustive pick (same subset, not only the
    same figures) on random layouts, at the singular reference (spread 0) and away from it;
    only rows flagged ill-conditioned may differ, and they are rare."""
    J, act = _budget_jacobians(120, seed, spread)
    fast, ill, _ = _budget._budget(J, act, 4)
    ref = _budget._budget_exhaustive(J, act, 4)
    same = (fast == ref).all((1, 2))
    assert (same | ill).all(), np.flatnonzero(~same & ~ill)
    assert ill.mean() < 0.05 and len(J) > 100
    # the pick is an optimum of the uncontrollable DOF (checked with the screen's ranks)
    assert (_ranks._unc(J, fast) == _ranks._unc(J, ref))[~ill].all()
