"""The batched fast screen: figures of many layouts in a few numpy calls.

Every layout of a batch is padded to the same shape -- ``m`` limbs of ``KC`` columns
(joint coordinates, then contact coordinates, zero twists as padding) -- and stacked:

* ``J`` ``(B, m, KC, 6)``: each limb's spatial Jacobian (rows are twists, scaled units:
  lengths divided by the layout's length scale ``L``, as :func:`handsearch.engine.numeric.build`);
* ``A`` ``(B, 6m, m·KC + 6)``: the closure matrix ``[blockdiag(Jᵢᵀ) | −I …]``.

Zero columns change no rank, so with ``ρ`` the rank (singular values above
``RANK_TOL · max(1, σ₁)``, as the numeric engine) and ``n`` the real coordinates:

* object DOF ``= 6 + Σᵢ ρ(Jᵢ) − ρ(A)`` (the dimension of ``∩ᵢ span Jᵢ``),
* configuration DOF ``= n + 6 − ρ(A)``, idle DOF ``= n − Σᵢ ρ(Jᵢ)``,
* uncontrollable DOF: the same object-DOF formula with the actuated columns zeroed.

**Budget actuation** (``actuation: {policy: budget, max: k}``) picks, per layout, the
first subset in (size, lexicographic) order of at most ``k`` actuable coordinates with
the fewest uncontrollable DOF -- the pick of locking every subset -- from one
factorization of the closure's tangent space (:func:`_budget`).  Rows whose pick, or
whose generic figures, rest on a rank within ``GUARD`` of its tolerance are flagged
``ill_conditioned``: the screen's figure there is not sure (the judge decides the top).

**Generic configurations** are reached in the batch as the numeric engine does one
sample: a seeded random step of length ``step`` along the kernel of ``A`` (padding
removed), projected back onto the closure manifold by batched Newton iterations
(batched ``exp``/``log`` of twists, products of exponentials, minimal-norm steps), ``walk`` times.
Figures there are the screen's answer; the reference's are kept beside them and
``reference_singular`` says where they differ.  Rows whose Newton projection did not
converge keep the reference figures and are flagged ``converged = False``.

**Dexterity** is the inverse condition number ``σ_min⁺ / σ_max`` of the closure
(hand–object) Jacobian ``A`` at the reference pose, scaled units: 1 is isotropic, values
near 0 mean the reference is close to a singularity.

Examples
--------
>>> from handsearch.design.space import loads
>>> from handsearch.design import generate
>>> sp = loads('''
... name: s
... fingers: 2
... palm: {bases: {pattern: opposed, radius: 30}}
... finger: {topologies: [RR], axes: [tangential], length: 40, contact: {radius: 15, height: 60}}
... ''')
>>> cat = generate.catalog(sp)
>>> L = generate.chunk_layouts(cat, generate.chunks(cat)[0])
>>> r = screen(cat, L)
>>> r.object_dof.tolist(), r.uncontrollable_dof.tolist(), r.reference_singular.tolist()
([4], [1], [False])
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from handsearch.core import batched, kernels, linalg
from handsearch.core.tolerances import (
    GEOM_TOL,
    NEWTON_TOL,
    RANK_TOL,
    REG_RATIO,
    REG_STEP,
    SCREEN_WALK,
    ZERO_ROTATION,
)
from handsearch.design import primitives as prim
from handsearch.design.generate import Catalog, default_actuated
from handsearch.design.library import probe_hand
from handsearch.model.spec import ACTUABLE_TYPES, Contact, Joint, JointType

__all__ = [
    "SCREEN_VERSION",
    "ChoiceArrays",
    "ScreenResult",
    "choice_arrays",
    "scaled_twists",
    "screen",
]

STEP = SCREEN_WALK.step  #: tangent step (scaled units); the judge's is the same
WALK = SCREEN_WALK.steps  #: tangent steps per generic sample (the judge walks more)
EXTRA = SCREEN_WALK.extra  #: further steps at most, for rows whose walk ended on a singular locus
NEWTON_ITERS = 12
SHRINK = 6  #: step halvings tried when Newton fails
#: bumped by every change that moves screen figures (2: Newton steps by pivoted Cholesky,
#: walk directions by projection; 3: small products summed in index order without BLAS or
#: fused multiply-adds, the same floats on every CPU): an enumerate checkpoint or a search
#: study screened by another version is not resumed with this one (its rows would be mixed
#: with other figures)
SCREEN_VERSION = 3


# ----------------------------------------------------------------------------- arrays
@dataclass(frozen=True, slots=True, eq=False)
class ChoiceArrays:
    """Per choice, padded arrays the batch gathers from (see :func:`choice_arrays`)."""

    kc: int
    tw: np.ndarray  #: (nc, KC, 6) twists, palm units
    rot: np.ndarray  #: (nc, KC) column has a rotation part (its v is divided by L)
    valid: np.ndarray  #: (nc, KC) real coordinate
    actuable: np.ndarray  #: (nc, KC) R, P, H and U coordinates
    actuated: np.ndarray  #: (nc, KC) actuated under the space's all/chosen policy
    pts: np.ndarray  #: (nc, PP, 3) named points (padded by repetition)
    n_joints: np.ndarray  #: (nc,)
    names: tuple[tuple[str, ...], ...] = field(repr=False)  #: coordinate names, finger index 1
    prim_basis: tuple[np.ndarray, ...] = field(repr=False)  #: primitives' algebras (palm units)


@lru_cache(maxsize=8)
def choice_arrays(cat: Catalog) -> ChoiceArrays:
    """Padded twist arrays of every choice of a catalog (cached per catalog).

    Designs share joints, contacts and chains, so twists are computed once per joint
    geometry and contact, and names and actuation once per chain (the same floats as
    :meth:`handsearch.spec.Finger.limb_twists`, which the tests check).
    """
    designs = cat.designs
    per_top = {}  # topology -> (coordinate names, actuable mask, actuated mask, n joints)
    joint_tw: dict[tuple, np.ndarray] = {}
    contact_tw: dict[tuple, np.ndarray] = {}
    for c, d in enumerate(designs):
        if d.topology not in per_top:
            f = d.finger(1)
            coords = f.coordinates
            able = {x for j in f.joints if j.type in ACTUABLE_TYPES for x in j.coordinates}
            act = set(default_actuated(cat, [c]))
            per_top[d.topology] = (coords, [x in able for x in coords], [x in act for x in coords],
                                   len(f.joints))
    kpad = max(len(v[0]) for v in per_top.values())
    cpad = max(t.dof for t in {d.contact_type for d in designs})
    kc = max(kpad + cpad, 1)
    pp = max(v[3] + 1 for v in per_top.values())
    nc = len(designs)
    tw = np.zeros((nc, kc, 6))
    valid = np.zeros((nc, kc), bool)
    actuable = np.zeros((nc, kc), bool)
    actuated = np.zeros((nc, kc), bool)
    pts = np.zeros((nc, pp, 3))
    nj = np.zeros(nc, np.int64)
    names = []
    for c, d in enumerate(designs):
        coords, able, act, njoints = per_top[d.topology]
        rows = []
        for t, ax, pt in zip(d.topology, d.axes, d.points):
            key = (t, ax, pt, d.pitch if t == "H" else 0)
            got = joint_tw.get(key)
            if got is None:
                got = joint_tw[key] = Joint("A1", JointType(t), ax, pt, key[3]).twists()
            rows.append(got)
        ckey = (d.contact_type, d.contact_point, d.contact_normal)
        ct = contact_tw.get(ckey)
        if ct is None:
            ct = contact_tw[ckey] = Contact("C1", *ckey).twists()
        jt = np.concatenate(rows) if rows else np.zeros((0, 6))
        tw[c, : len(jt)] = jt
        tw[c, kpad : kpad + len(ct)] = ct
        valid[c, : len(jt)] = True
        valid[c, kpad : kpad + len(ct)] = True
        actuable[c, : len(coords)] = able
        actuated[c, : len(coords)] = act
        p = list(d.points) + [d.contact_point]
        pts[c, : len(p)] = [[float(x) for x in q] for q in p]
        pts[c, len(p) :] = pts[c, 0]
        nj[c] = njoints
        names.append(coords)
    rot = np.linalg.norm(tw[..., :3], axis=-1) > ZERO_ROTATION
    probe = probe_hand(cat.space.reference)
    basis = tuple(prim.algebra(prim.product(p, probe)) for p in cat.space.primitives)
    return ChoiceArrays(kc, tw, rot, valid, actuable, actuated, pts, nj, tuple(names), basis)


# ------------------------------------------------------------------------ batch maths

def _limbs(tw: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Spatial Jacobians ``(B, m, KC, 6)`` and end displacements ``(B, m, 4, 4)``."""
    return kernels.limbs(tw, theta)


def _closure(J: np.ndarray) -> np.ndarray:
    return kernels.closure_matrix(J)


def _project(tw, theta, g, iters=NEWTON_ITERS):
    """Batched Newton projection onto the closure manifold (:func:`handsearch.core.kernels.project`):
    θ, g, residual, and the limb Jacobians at the returned θ with the rows where they are
    that (``fresh``).

    Steps are minimal-norm solutions ``dx = −A_pᵀ (A_p A_pᵀ)⁻¹ r_p`` on the equations ``p``
    a pivoted Cholesky factorization of the ``6m × 6m`` Gram matrix keeps
    (:func:`handsearch.core.kernels.newton_step`): a plain damped solve amplifies the
    residual's component outside the range of ``A`` (dependent equations, as every
    overconstrained hand has) and can drag Newton onto another branch.
    """
    return kernels.project(tw, theta, g, iters, NEWTON_TOL)


def _intersection(J: np.ndarray, rJ: np.ndarray, extra: np.ndarray | None = None, r_extra=0) -> np.ndarray:
    """``dim ∩ᵢ span Jᵢ`` (and ``∩ span extra`` when given), from ranks ``rJ`` (B, m)."""
    tot = rJ.sum(1)
    if extra is not None:
        tot = tot + r_extra
    return tot - _coupling_rank(J, extra)


def _coupling_rank(J: np.ndarray, extra: np.ndarray | None = None, guard: float | None = None):
    """``ρ`` of the coupling (:func:`handsearch.core.kernels.coupling`) of the limbs' column
    blocks (and ``extra``); 0 for one block.  With ``guard``: ``(ρ, near)``
    (:func:`handsearch.core.linalg.batch_rank`)."""
    if J.shape[1] + (extra is not None) == 1:
        r = np.zeros(len(J), np.int64)
        return r if guard is None else (r, np.zeros(len(J), bool))
    return linalg.coupling_rank(J, extra, guard)


def _dims(J, valid, locked, rC=None, guard=None):
    """(config, object, idle, uncontrollable) DOF, the limb ranks, the locked Jacobians and
    their ranks, from stacked Jacobians.  With ``guard`` also ``near``: the rows where one of
    these rank decisions (limbs, their coupling, both with the actuated columns locked) lies
    within ``guard`` of its tolerance.  ``rC``: what :func:`_coupling_rank` of ``J`` (with
    the same ``guard``) gives, when already known."""

    def pair(x):  # (ranks, near) with or without a guard
        return x if guard is not None else (x, np.zeros(x.shape, bool))

    rJ, nJ = pair(linalg.batch_rank(np.swapaxes(J, -1, -2), guard))
    cJ, nC = pair(_coupling_rank(J, guard=guard) if rC is None else rC)
    obj = rJ.sum(1) - cJ
    n = valid.sum((1, 2))
    idle = n - rJ.sum(1)
    F = J * (~locked)[..., None]
    rF, nF = pair(linalg.batch_rank(np.swapaxes(F, -1, -2), guard))
    cF, nCF = pair(_coupling_rank(F, guard=guard))
    out = (idle + obj, obj, idle, rF.sum(1) - cF, rJ, F, rF)
    return out if guard is None else (out, nJ.any(1) | nC | nF.any(1) | nCF)


def _unc(J, locked):
    F = J * (~locked)[..., None]
    rF = linalg.batch_rank(np.swapaxes(F, -1, -2))
    return _intersection(F, rF)


def _irregular(tw, theta, g, J, valid, z, m, kc) -> np.ndarray:
    """Rows whose configuration is a singular point of the closure manifold (batched).

    One random kernel direction per row, both senses: at a regular point Newton's
    projection of a step ``t·k`` moves ``θ`` by ``O(t²)``; along a direction that does
    not extend to finite motion (a random one, almost surely, at a singular point) it
    moves by ``O(t)`` (:func:`handsearch.engine.numeric.regular` tests every direction).
    """
    d = _kernel_step(J, valid, z, m, kc)
    d *= REG_STEP / STEP
    B = len(theta)
    # both senses in one projection (rows are projected independently)
    th1 = np.concatenate([theta + 1.0 * d[:, : m * kc], theta + -1.0 * d[:, : m * kc]])
    g1 = kernels.exp6_left(np.concatenate([1.0 * d[:, m * kc :], -1.0 * d[:, m * kc :]]), np.concatenate([g, g]))
    th2, _, res, _, _ = _project(np.concatenate([tw, tw]), th1, g1)
    moved = np.linalg.norm(th2 - th1, axis=1)
    bad = (moved > REG_RATIO * REG_STEP) | ~(res < 1e3 * NEWTON_TOL)
    return bad[:B] | bad[B:]


def _kernel_step(J, valid, z, m, kc):
    """A random unit-free step along the closure manifold's tangent (θ and δ parts): the
    row's standard normal draws ``z`` ``(B, m·kc)`` projected on the kernel of the limbs'
    coupling, scaled to length ``STEP``."""
    B = len(J)
    n = m * kc
    # z projected on the kernel: the step depends on the kernel only, not on the basis a
    # factorization would pick inside it (arbitrary within a repeated singular value)
    th = z if m == 1 else kernels.coupling_kernel_projection(J, z, RANK_TOL)
    th = th * valid.reshape(B, n)
    delta = batched.mv(np.swapaxes(J[:, 0], -1, -2), th[:, :kc])  # X₁ θ₁ (no BLAS: the same floats on any CPU)
    d = np.concatenate([th, delta], 1)
    nrm = np.linalg.norm(d, axis=1)
    return d * np.where(nrm > 1e-300, STEP / np.maximum(nrm, 1e-300), 0.0)[:, None]


# ------------------------------------------------------------------------ the screen
@dataclass(frozen=True, slots=True, eq=False)
class ScreenResult:
    """Screen figures of a batch (arrays over layouts; see the module docstring)."""

    object_dof: np.ndarray
    uncontrollable_dof: np.ndarray
    idle_dof: np.ndarray
    config_dof: np.ndarray
    ref_object_dof: np.ndarray
    ref_uncontrollable_dof: np.ndarray
    ref_idle_dof: np.ndarray
    reference_singular: np.ndarray
    converged: np.ndarray
    dexterity: np.ndarray
    n_joints: np.ndarray
    n_coordinates: np.ndarray
    actuated: np.ndarray  #: (B, m·KC) actuated columns
    primitives: np.ndarray  #: (B, n_primitives) first-order "meets"
    #: (B,) a rank the generic figures or the budget pick rest on lies within ``GUARD`` of
    #: its tolerance (a walk that ended next to a singular locus): rounding could decide it
    ill_conditioned: np.ndarray | None = None
    #: the generic configuration: (B, m·KC) coordinate values (lengths in units of
    #: ``scale``), (B, 4, 4) object displacement (scaled), (B,) length scales
    theta: np.ndarray | None = None
    g: np.ndarray | None = None
    scale: np.ndarray | None = None

    @property
    def controllable_dof(self) -> np.ndarray:
        return self.object_dof - self.uncontrollable_dof

    def actuated_names(self, cat: Catalog, L: np.ndarray, b: int) -> tuple[str, ...]:
        ca = choice_arrays(cat)
        mask = self.actuated[b].reshape(len(L[b]), ca.kc)
        out = []
        for i, c in enumerate(L[b]):
            names = ca.names[c]
            for j, on in enumerate(mask[i][: len(names)]):
                if on:
                    nm = names[j]
                    out.append(_rename(nm, i + 1))
        return tuple(out)


def _rename(name: str, finger: int) -> str:
    """Coordinate names of choice arrays are built for finger 1 (``A1.2``): renumber."""
    base, _, sub = name.partition(".")
    return f"{base[:-1]}{finger}" + (f".{sub}" if sub else "")


def scaled_twists(cat: Catalog, ca: ChoiceArrays, L: np.ndarray):
    """The layouts' padded limb twists in scaled units, their length scales and the valid mask.

    Rotations' linear parts are divided by each layout's length scale (translations stay
    unit), as :func:`handsearch.engine.numeric.build` does for one hand.
    """
    O = np.array([float(x) for x in cat.space.reference])
    scale = _scale(ca, L, O)
    tw = ca.tw[L].copy()
    rot = ca.rot[L]
    tw[..., 3:] = np.where(rot[..., None], tw[..., 3:] / scale[:, None, None, None], tw[..., 3:])
    return tw, scale, ca.valid[L]


def _scale(ca: ChoiceArrays, L: np.ndarray, O: np.ndarray) -> np.ndarray:
    B = L.shape[0]
    P = ca.pts[L].reshape(B, -1, 3)
    P = np.concatenate([P, np.broadcast_to(O, (B, 1, 3))], 1)
    d = kernels.max_distance(P)
    return np.where(d > GEOM_TOL, d, 1.0)


def _budget_exhaustive(J, actuable, kmax, rows=None, start=None):
    """Reference budget pick: every subset, smallest first (the pre-factorization path).

    Per row, the first subset in ``(size, itertools.combinations)`` order with the
    fewest uncontrollable DOF among subsets of the actuable columns of size ≤ ``kmax``.
    ``rows`` restricts the search (other rows come back empty); ``start`` ``(unc, mask,
    bound)``, arrays over ``rows``, seeds it with the best over the sizes ``≤ |mask|``
    (so only larger subsets are tried) and stops a row once it reaches ``bound``.
    """
    B, m, kc, _ = J.shape
    rows = np.arange(B) if rows is None else np.asarray(rows)
    flat = actuable.reshape(B, -1)
    best_unc = np.full(B, 10**6)
    best = np.zeros_like(flat)
    first = np.zeros(B, np.int64)
    bound = np.zeros(B, np.int64)
    if start is not None:
        best_unc[rows], best[rows], bound[rows] = start
        first[rows] = best[rows].sum(1) + 1
    pats, inv = np.unique(np.column_stack([flat[rows], first[rows]]), axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    for pi, pat in enumerate(pats):
        sub = rows[inv == pi]
        pos = np.flatnonzero(pat[:-1])
        Jr = J[sub]
        for size in range(int(pat[-1]), min(kmax, len(pos)) + 1):
            if (best_unc[sub] <= bound[sub]).all():
                break
            for comb in itertools.combinations(pos, size):
                act = np.zeros(m * kc, bool)
                act[list(comb)] = True
                locked = np.broadcast_to(act.reshape(m, kc), (len(sub), m, kc))
                u = _unc(Jr, locked)
                better = u < best_unc[sub]
                best_unc[sub[better]] = u[better]
                best[sub[better]] = act
    return best.reshape(B, m, kc)


GUARD = 1e3  #: a figure within this factor of its tolerance is ill-conditioned
ROW_TOL = 1e-7  #: zero tolerance of rows of orthonormal bases (norms ≤ 1)
QMAX = 3  #: idle dimensions a limb's actuable rows may see on the fast path


def _ambiguous(x: np.ndarray, tol) -> np.ndarray:
    """Values within ``GUARD`` of their tolerance ``tol`` (either side)."""
    return (x > tol / GUARD) & (x < tol * GUARD)


def _budget(J, actuable, kmax, rC=None):
    """Per row: the smallest actuated subset (≤ kmax) with least uncontrollable DOF.

    The pick of :func:`_budget_exhaustive` (first in ``(size, combinations)`` order
    with the fewest uncontrollable DOF) from one factorization per row.

    With ``x = (θ, δ)`` the closure coordinates, ``K`` the tangent space of the closure
    manifold, ``I ⊂ K`` the idle motions (``δ = 0``) and ``d = dim K − dim I`` the object
    DOF, locking the coordinates ``S`` leaves ``d − f(S)`` uncontrollable DOF, where
    ``f(S) = rank N_S − rank Nᴵ_S`` (``N``, ``Nᴵ`` bases of ``K`` and ``I``, rows by
    coordinate) is the dimension of the combinations of the functionals ``x_j``
    (``j ∈ S``) that vanish on ``I``.  Idle motions live in one limb each.  A subset
    splits uniquely into its *pivots* -- per limb, the rows whose idle components
    ``a_j = x_j|I`` are independent of those of earlier rows of the subset -- and the
    rest ``T``; then ``f(S)`` is the rank, in the linear matroid of the vectors
    ``b_j − Σ c_p b_p`` (``a_j = Σ c_p a_p`` over the earlier pivots of ``j``'s limb;
    ``b_j`` the functional ``x_j`` on ``K ⊖ I``), of ``T``.  For each pivot set the
    index-order greedy pass gives the Gale-minimal basis, so the best pivot set by
    ``(f, |S|, lexicographic)`` gives the exhaustive pick.  Pivot sets are tried only
    for rows the empty one leaves below the bound ``min(kmax, d)``.

    ``rC`` is :func:`_coupling_rank` of ``J`` when already known.  Returns the
    ``(B, m, kc)`` pick, ``ill`` (rows whose decisions rest on a singular value or residual
    within ``GUARD`` of its tolerance: decided, but flagged) and the rows whose limbs see
    more than ``QMAX`` idle dimensions (exhaustive path).
    """
    B, m, kc, _ = J.shape
    n = m * kc
    P = actuable.reshape(B, n)
    # limb ranks and idle motions (left null space of each limb Jacobian)
    U, sJ, _ = np.linalg.svd(J, full_matrices=True)  # (B, m, kc, kc), (B, m, min)
    tolJ = RANK_TOL * np.maximum(1.0, sJ[..., :1])
    rJ = (sJ > tolJ).sum(-1)
    ill = _ambiguous(sJ, tolJ).any((1, 2))
    Ui = U * (np.arange(kc)[None, None, :] >= rJ[..., None])[:, :, None, :]
    # tangent space of the closure manifold
    A = _closure(J)
    rA, nearA = linalg.batch_rank(A, GUARD)  # the SVD rule, by pivoted QR where its bounds prove it
    ill |= nearA
    d = 6 + rJ.sum(1) - rA
    # the two rank routes to the object DOF disagree
    ill |= d != rJ.sum(1) - (_coupling_rank(J) if rC is None else rC)
    # only the columns some row can actuate
    cols = np.flatnonzero(P.any(0))
    nc = len(cols)
    limb = cols // kc
    Pc = P[:, cols]
    # the functional x_j on K, as a vector: column j of the projector on K = ker A
    Q, _ = kernels.row_basis(A, RANK_TOL)
    X = np.eye(n + 6)[:, cols] - np.swapaxes(Q, 1, 2) @ Q[:, :, cols]  # (B, n+6, nc)
    a = Ui.reshape(B, n, kc)[:, cols]  # idle components (in the limb's idle basis)
    for i in np.unique(limb):
        c = cols[limb == i]
        Ub = Ui[:, i]
        X[:, i * kc : (i + 1) * kc, limb == i] -= Ub @ np.swapaxes(Ub[:, c - i * kc], -1, -2)
    X *= Pc[:, None, :]
    # x_j on K ⊖ I in an orthonormal basis of X's columns (which one: nothing below depends
    # on it but through rounding); K ⊖ I has at most 6 dimensions
    Qx, _ = kernels.row_basis(np.ascontiguousarray(np.swapaxes(X, 1, 2)), RANK_TOL)
    r6 = min(6, nc)
    b = np.swapaxes(X, 1, 2) @ np.swapaxes(Qx[:, :r6], 1, 2)  # (B, nc, r6)
    anorm = np.linalg.norm(a, axis=-1) * Pc
    ill |= _ambiguous(anorm, ROW_TOL).any(1)
    idle = anorm >= ROW_TOL
    free = Pc & ~idle
    # per limb: its idle rows (column numbers, index order) and the rank they see
    limbs = np.unique(limb)
    hcount = np.zeros((B, m), np.int64)
    qa = np.zeros((B, m), np.int64)
    idx = np.full((B, m, nc), -1)
    for i in limbs:
        sel = np.flatnonzero(limb == i)
        hi = idle[:, sel]
        sa = np.linalg.svd(a[:, sel] * hi[..., None], compute_uv=False)
        ill |= _ambiguous(sa, ROW_TOL).any(1)
        qa[:, i] = (sa >= ROW_TOL).sum(1)
        hcount[:, i] = hi.sum(1)
        srt = np.sort(np.where(hi, sel[None, :], nc), axis=1)
        idx[:, i, : len(sel)] = np.where(srt < nc, srt, -1)
    complex_ = (qa > QMAX).any(1)
    f0, mask0 = _pivot_greedy(np.zeros((B, m, 1), np.int64) - 1, np.arange(B), b, a, idle, free,
                              limb, np.minimum(kmax, d), ill)
    best_mask = mask0
    rest = np.flatnonzero((f0 < np.minimum(kmax, d)) & ~complex_ & (hcount.sum(1) > 0))
    if len(rest):
        hmax, qmax = hcount[rest].max(0), np.minimum(qa[rest].max(0), QMAX)
        opts = [[c for q in range(int(qmax[i]) + 1) for c in itertools.combinations(range(int(hmax[i])), q)]
                for i in range(m)]
        qcap = max(1, int(qmax.max()))
        configs = np.full((int(np.prod([len(o) for o in opts])), m, qcap), -1, np.int64)
        for c, combo in enumerate(itertools.product(*opts)):
            for i, o in enumerate(combo):
                configs[c, i, : len(o)] = o
        csize = (configs >= 0).sum(2)  # (C, m)
        npiv = csize.sum(1)
        # which pivot sets fit a row depends on its counts, d and f0 only: once per pattern
        pat, inv = np.unique(np.column_stack([hcount[rest], qa[rest], d[rest], f0[rest]]), axis=0,
                             return_inverse=True)
        hc, qp, dp, fp = pat[:, :m], pat[:, m : 2 * m], pat[:, 2 * m], pat[:, 2 * m + 1]
        ok = ((configs.max(2)[None] < hc[:, None]) & (csize[None] <= qp[:, None])).all(-1)
        # a pivot set can only win with more f than the empty one
        ok &= (npiv[None, :] > 0) & (np.minimum(kmax - npiv[None, :], dp[:, None]) > fp[:, None])
        pi, rc = np.nonzero(ok[inv.reshape(-1)])
        rb = rest[pi]
        piv = np.where(configs[rc] >= 0,
                       idx[rb[:, None, None], np.arange(m)[None, :, None], np.maximum(configs[rc], 0)], -1)
        f1, mask1 = _pivot_greedy(piv, rb, b, a, idle, free, limb, np.minimum(kmax - npiv[rc], d[rb]), ill)
        # the best per row: most f, then fewest coordinates, then lexicographically first
        # (for equal sizes: the largest mask read with coordinate 0 as the top bit)
        rows = np.concatenate([np.arange(B), rb])
        f = np.concatenate([f0, f1])
        masks = np.concatenate([mask0, mask1])
        lexv = masks.astype(np.int64) @ (1 << np.arange(nc - 1, -1, -1, dtype=np.int64))
        order = np.lexsort((-lexv, masks.sum(1), -f, rows))
        first = np.ones(len(rows), bool)
        first[1:] = rows[order][1:] != rows[order][:-1]
        win = order[first]
        best_mask = masks[win]
    out = np.zeros((B, n), bool)
    out[:, cols] = best_mask
    out = out.reshape(B, m, kc)
    slow = np.flatnonzero(complex_)
    if len(slow):
        out[slow] = _budget_exhaustive(J, actuable, kmax, slow)[slow]
    return out, ill, complex_


def _pivot_greedy(piv, rb, b, a, idle, free, limb, target, ill):
    """Greedy bases for (row, pivot set) pairs (:func:`handsearch.core.kernels.pivot_greedy`)."""
    return kernels.pivot_greedy(piv, rb, b, a, idle, free, limb, target, ill, ROW_TOL, GUARD)


#: the Gram matrix's eigenvalues give the singular values to ``ε·σ_max² / σ`` (absolute):
#: where the smallest kept one, or one near the rank tolerance, is below this share of
#: ``σ_max`` the rows take the SVD (about 1e-9 relative error above it, far below 6 digits)
GRAM_FLOOR = 1e-3


def _dexterity(J0: np.ndarray) -> np.ndarray:
    """``σ_min⁺ / σ_max`` of the closure matrix ``A`` at the reference (0 where it is zero).

    From the eigenvalues of ``A Aᵀ`` (a symmetric eigensolver: half the SVD's time), the SVD
    where those lose the digits the table shows (:data:`GRAM_FLOOR`)."""
    A = _closure(J0)
    lam = np.linalg.eigvalsh(A @ np.swapaxes(A, 1, 2))[:, ::-1]
    s0 = np.sqrt(np.maximum(lam, 0.0))
    out, unsure = _dex_from(s0)
    floor = GRAM_FLOOR * np.maximum(s0[:, :1], 1e-300)
    unsure |= ((s0 > 0) & (s0 < floor)).any(-1)  # a small singular value: live or not, its digits are lost
    if unsure.any():
        out[unsure] = _dex_from(np.linalg.svd(A[unsure], compute_uv=False))[0]
    return out


def _dex_from(s0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Dexterity from singular values ``s0`` ``(B, k)`` (descending), and the rows without one."""
    tol0 = RANK_TOL * np.maximum(1.0, s0[:, :1])
    live = s0 > tol0
    smin = np.where(live, s0, np.inf).min(-1)
    out = np.where(live.any(-1), np.where(np.isfinite(smin), smin, 0.0) / np.maximum(s0[:, 0], 1e-300), 0.0)
    return out, ~live.any(-1)


def _noise(seed, row_seeds, B: int):
    """``draw(rows, n)``: standard normals ``(len(rows), n)`` for the walk's ``rows``.

    One generator for the call (``seed``), or one per row (``row_seeds``): then a row's
    draws, and so its figures, do not depend on the rows screened with it.
    """
    if row_seeds is None:
        rng = np.random.default_rng(seed)
        return lambda rows, n: rng.standard_normal((len(rows), n))
    if len(row_seeds) != B:
        raise ValueError(f"screen: {len(row_seeds)} row seeds for {B} layouts")
    gens = [np.random.default_rng(s) for s in row_seeds]
    return lambda rows, n: np.array([gens[r].standard_normal(n) for r in rows]).reshape(len(rows), n)


def _walk(tw, valid, J0, draw, m: int, kc: int):
    """Generic configurations: ``WALK`` seeded kernel steps projected back by Newton (halved
    on failure), then up to ``EXTRA`` more where the walk ended on a singular locus.
    ``draw`` gives the random numbers (:func:`_noise`).  Returns θ, g, converged and the
    limb Jacobians there."""
    B = len(tw)
    theta = np.zeros((B, m * kc))
    g = np.broadcast_to(np.eye(4), (B, 4, 4)).copy()
    converged = np.ones(B, bool)
    J = J0.copy()
    rows = np.arange(B)
    for step in range(WALK + EXTRA):
        if step >= WALK:
            # walk on only where the walk ended on a singular locus of the closure
            # manifold (as numeric.sample_configs does): Newton is drawn to those
            z = draw(rows, m * kc)
            rows = rows[_irregular(tw[rows], theta[rows], g[rows], J[rows], valid[rows], z, m, kc)]
            if not len(rows):
                break
        d = _kernel_step(J[rows], valid[rows], draw(rows, m * kc), m, kc)
        pending = np.arange(len(rows))
        stale = np.ones(B, bool)  # rows whose J is not yet the one at their θ
        for _shrink in range(SHRINK):  # as numeric.sample_configs: halve the step on failure
            idx = rows[pending]
            th1 = theta[idx] + d[pending, : m * kc]
            g1 = kernels.exp6_left(d[pending, m * kc :], g[idx])
            th1, g1, res, J1, fresh = _project(tw[idx], th1, g1)
            ok = res < 1e3 * NEWTON_TOL
            theta[idx[ok]] = th1[ok]
            g[idx[ok]] = g1[ok]
            J[idx[ok & fresh]] = J1[ok & fresh]  # Newton's last evaluation was at this θ
            stale[idx[ok & fresh]] = False
            pending = pending[~ok]
            if not len(pending):
                break
            d[pending] /= 2
        if step < WALK:  # an extra step that fails keeps the configuration reached
            converged[rows[pending]] = False
        redo = rows[stale[rows]]
        if len(redo):
            J[redo], _ = _limbs(tw[redo], theta[redo].reshape(len(redo), m, kc))
    return theta, g, converged, J


def _first_order_primitives(ca: ChoiceArrays, scale, J0, rJ0, F, rF, keys=None) -> np.ndarray:
    """``(B, n_primitives)``: each primitive's tangent lies in every limb's twist span at the
    reference, and meets the uncontrollable twists ``F`` only in 0 (first order).

    ``keys`` ``(B, m)`` (optional): rows with the same key of a limb have the same reference
    Jacobian of that limb and the same scale (choice numbers of one scale), so its tangent
    test is factorised once per key.  The overlap with ``F`` is computed only where the
    tangent test passed (elsewhere the verdict is no).  Both give the same matrices to the
    same factorizations as testing every row.
    """
    B, m = J0.shape[:2]
    npr = len(ca.prim_basis)
    prims = np.zeros((B, npr), bool)
    if npr:
        kp = 6
        P = np.zeros((npr, kp, 6))
        rP = np.zeros(npr, np.int64)
        for k, b in enumerate(ca.prim_basis):
            P[k, : len(b)] = b
            rP[k] = linalg.batch_rank(b[None])[0] if len(b) else 0
        Ps = np.broadcast_to(P, (B, npr, kp, 6)).copy()
        Ps[..., 3:] /= scale[:, None, None, None]
        # tangent of P inside every limb's twist span at the reference
        # (limb by limb, only the pairs still in: a failed limb decides the pair)
        tangent = np.broadcast_to(rP > 0, (B, npr)).copy()
        if keys is not None:
            scales, scale_no = np.unique(scale, return_inverse=True)
        for i in range(m):
            bi, ki = np.nonzero(tangent)
            if not len(bi):
                break
            if keys is None:
                rep, inv = np.arange(len(bi)), np.arange(len(bi))
            else:
                # one integer per (key, scale, primitive): a 1-D unique, not a row-wise one
                code = (keys[bi, i] * (len(scales) + 1) + scale_no[bi]) * npr + ki
                _, rep, inv = np.unique(code, return_index=True, return_inverse=True)
            br, kr = bi[rep], ki[rep]
            stacked = np.concatenate([Ps[br, kr], J0[br, i]], 1)
            tangent[bi, ki] = (linalg.batch_rank(stacked) == rJ0[br, i])[inv]
        # dim(P ∩ uncontrollable twists) at the generic configuration, where it decides
        bi, ki = np.nonzero(tangent)
        if len(bi):
            ext = np.swapaxes(Ps[bi, ki], -1, -2)
            ov = _intersection(F[bi], rF[bi], ext, rP[ki])
            prims[bi, ki] = ov == 0

    return prims


def screen(cat: Catalog, L: np.ndarray, seed: int = 0, perturb: bool = True, row_seeds=None) -> ScreenResult:
    """Screen figures of layouts ``L`` ``(B, m)`` (choice numbers) of catalog ``cat``.

    ``seed`` seeds the generic-configuration steps (one generator per call: screen a
    fixed chunk with a fixed seed for reproducible rows); ``row_seeds`` (``B`` seeds, any
    :func:`numpy.random.default_rng` seed each) gives each row its own generator instead,
    so that a row's figures depend on its layout and seed only (the search's use).
    """
    L = np.asarray(L, dtype=np.int64)
    ca = choice_arrays(cat)
    B, m = L.shape
    kc = ca.kc
    tw, scale, valid = scaled_twists(cat, ca, L)
    pol = cat.space.actuation

    # reference pose: the Jacobians are the twists themselves
    J0 = tw
    dexterity = _dexterity(J0)
    # generic configuration
    if perturb:
        theta, g, converged, J = _walk(tw, valid, J0, _noise(seed, row_seeds, B), m, kc)
    else:
        theta = np.zeros((B, m * kc))
        g = np.broadcast_to(np.eye(4), (B, 4, 4)).copy()
        converged, J = np.ones(B, bool), J0.copy()
    rC = _coupling_rank(J, guard=GUARD)
    if pol.policy == "budget":
        act, ill, _ = _budget(J, ca.actuable[L], pol.max, rC[0])
    else:
        act, ill = ca.actuated[L], np.zeros(B, bool)
    (cfg, obj, idle, unc, _, F, rF), near = _dims(J, valid, act, rC, GUARD)
    ill = ill | near
    if perturb:
        rcfg, robj, ridle, runc, rJ0, F0, rF0 = _dims(J0, valid, act)
    else:
        rcfg, robj, ridle, runc = cfg, obj, idle, unc
        rJ0, F0, rF0 = linalg.batch_rank(np.swapaxes(J0, -1, -2)), F, rF
    ref_sing = (cfg != rcfg) | (obj != robj) | (idle != ridle) | (unc != runc)
    # uncontrollable twists for the primitives: at the reference when it is regular
    F = np.where(ref_sing[:, None, None, None], F, F0)
    rF = np.where(ref_sing[:, None], rF, rF0)

    prims = _first_order_primitives(ca, scale, J0, rJ0, F, rF, L)
    return ScreenResult(
        object_dof=obj, uncontrollable_dof=unc, idle_dof=idle, config_dof=cfg,
        ref_object_dof=robj, ref_uncontrollable_dof=runc, ref_idle_dof=ridle,
        reference_singular=ref_sing & converged, converged=converged, dexterity=dexterity,
        n_joints=ca.n_joints[L].sum(1), n_coordinates=valid.sum((1, 2)),
        actuated=act.reshape(B, -1), primitives=prims, ill_conditioned=ill,
        theta=theta, g=g, scale=scale,
    )
