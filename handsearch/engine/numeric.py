"""The numeric engine (the judge): figures on the closure manifold, finite membership.

Each limb (finger joints followed by its contact pair) is a product of exponentials
``F_i(θ_i) = Π exp(ξ_j θ_j)`` of unit twists taken at the reference pose.  A
configuration is ``(θ, g)`` with ``F_i(θ_i) = g`` for every limb, ``g`` the object's
displacement from its reference pose (palm frame).  The closure manifold ``𝒞`` is the
set of such configurations; the object's motion set is its image ``{g}``.

Figures are taken at *generic* configurations: random steps along the tangent of 𝒞
from the reference, projected back onto 𝒞 by Newton's method (minimal-norm steps).
The reference pose is evaluated too, and reported as singular when its figures differ.

All work is in scaled units: lengths are divided by the hand's length scale ``L``
(largest distance between named points), so twists, residuals and tolerances are
dimensionless; a residual of ``1e-9`` means ``1e-9·L``.

Examples
--------
>>> from handsearch.model.handfile import load_hand
>>> fig = figures(load_hand("search_spaces/hands/2F-2RR.yaml"))
>>> fig.object_dof, fig.uncontrollable_dof, fig.idle_dof, fig.reference_singular
(4, 1, 0, False)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from handsearch.core import batched, kernels, linalg, screws
from handsearch.core.tolerances import (
    FINITE_TOL,
    JUDGE_WALK,
    MOVED_TOL,
    NEWTON_TOL,
    REG_RATIO,
    REG_STEP,
    ZERO_ROTATION,
)
from handsearch.errors import NumericError
from handsearch.model.spec import CouplingType, HandSpec

__all__ = [
    "Config",
    "Figures",
    "Model",
    "NumericFigures",
    "advance",
    "build",
    "closure_matrix",
    "contains",
    "figures",
    "figures_at",
    "fk",
    "held_twists",
    "limb_jacobian",
    "member_residual",
    "project",
    "reference_config",
    "regular",
    "sample_configs",
    "solve_coupled",
    "solve_limb",
    "solve_limbs",
    "tangent",
    "to_palm_twists",
    "to_scaled_displacement",
    "walk",
]



@dataclass(frozen=True, slots=True, eq=False)
class Model:
    """Scaled screw model of a hand (immutable)."""

    hand: HandSpec
    scale: float
    limbs: tuple[np.ndarray, ...]  #: per limb (k_i, 6) scaled unit twists
    names: tuple[str, ...]  #: variable names, limb by limb (joint then contact coordinates)
    offsets: tuple[int, ...]  #: start of each limb in θ (len = n_limbs + 1)
    is_joint: np.ndarray  #: bool mask over θ: True for joint coordinates
    actuated: np.ndarray  #: indices of actuated coordinates in θ (coupled ones excluded)
    #: (c, n) linkage-coupling constraints ``C θ = 0`` (unit rows); empty without couplings
    couplings: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    #: (k, n) rows held at zero when every actuator is locked (coupled groups included)
    actuated_rows: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def n(self) -> int:
        return self.offsets[-1]

    def index(self, coordinate: str) -> int:
        return self.names.index(coordinate)

    def lock_rows(self, actuators) -> np.ndarray:
        """Rows ``(k, n)`` of θ held at zero when ``actuators`` (coordinates or couplings) lock."""
        return _rows(self.hand, self.hand.lock_rows(actuators), self.names, _factors(self.limbs, self.scale))


@dataclass(frozen=True, slots=True, eq=False)
class Config:
    """A configuration ``(θ, g)`` (scaled units)."""

    theta: np.ndarray
    g: np.ndarray
    residual: float = 0.0


@dataclass(frozen=True, slots=True)
class Figures:
    """Dimensions at one configuration, and bases of the object's twists (palm units)."""

    config_dof: int
    object_dof: int
    idle_dof: int
    uncontrollable_dof: int
    object_twists: np.ndarray = field(repr=False, compare=False)
    uncontrollable_twists: np.ndarray = field(repr=False, compare=False)
    locked: tuple[str, ...] = field(default=(), compare=False)

    def key(self) -> tuple[int, int, int, int]:
        return (self.config_dof, self.object_dof, self.idle_dof, self.uncontrollable_dof)


@dataclass(frozen=True, slots=True)
class NumericFigures:
    """Generic figures (the answer) beside the reference pose's."""

    generic: Figures
    reference: Figures
    samples: tuple[Figures, ...] = field(repr=False)
    configs: tuple[Config, ...] = field(repr=False, compare=False)
    moved: tuple[bool, ...] = field(default=(), repr=False, compare=False)  #: samples that left the reference
    regular: tuple[bool, ...] = field(default=(), repr=False, compare=False)  #: samples at regular points of 𝒞

    object_dof = property(lambda s: s.generic.object_dof)
    config_dof = property(lambda s: s.generic.config_dof)
    idle_dof = property(lambda s: s.generic.idle_dof)
    uncontrollable_dof = property(lambda s: s.generic.uncontrollable_dof)

    @property
    def reference_singular(self) -> bool:
        """The reference pose gives other figures than generic configurations near it."""
        return self.reference.key() != self.generic.key()

    @property
    def samples_agree(self) -> bool:
        return all(f.key() == self.generic.key() for f in self.samples)


# ----------------------------------------------------------------------------- model


def build(hand: HandSpec, locked=()) -> Model:
    """Scaled screw model of ``hand``; ``locked`` joint coordinates are held at the reference.

    Holding a coordinate at its reference value removes its twist from the limb, so the
    model with ``locked = hand.actuated`` describes the motions left uncontrollable
    (a linkage coupling's name removes its whole group).  Linkage couplings, and the
    combination a locked tendon holds, become linear constraint rows ``Model.couplings`` of
    the closure equations (:func:`closure_matrix`); ``Model.actuated_rows`` are the rows a
    locked set of every actuator holds at zero.
    """
    L = hand.length_scale()
    locked = set(locked)
    held = []  # locked tendons: the combination they hold joins the constraint rows
    for k in hand.couplings:
        if k.name in locked:
            locked.discard(k.name)
            if k.type is CouplingType.LINKAGE:  # a locked linkage holds every joint of its group
                locked |= set(k.joints)
            else:
                held.extend(k.lock_rows())
    unknown = locked - set(hand.coordinates)
    if unknown:
        raise ValueError(f"cannot lock unknown joint coordinates {sorted(unknown)}")
    limbs, names, offsets, mask = [], [], [0], []
    for f in hand.fingers:
        keep = [c not in locked for c in f.coordinates] + [True] * len(f.contact.coordinates)
        tw = np.array([linalg.scaled_twist(x, L) for x, k in zip(f.limb_twists(), keep) if k]).reshape(-1, 6)
        limbs.append(tw)
        kept = [c for c in f.coordinates if c not in locked]
        names += kept + list(f.contact.coordinates)
        mask += [True] * len(kept) + [False] * len(f.contact.coordinates)
        offsets.append(offsets[-1] + len(tw))
    act = np.array([names.index(a) for a in hand.actuated if a not in locked and a in names], dtype=int)
    factors = _factors(limbs, L)
    C = _rows(hand, hand.constraint_rows() + tuple(held), names, factors)
    locks = _rows(hand, hand.lock_rows(hand.actuated), names, factors)
    return Model(hand, L, tuple(limbs), tuple(names), tuple(offsets), np.array(mask, bool), act, C, locks)


def _factors(limbs, L: float) -> np.ndarray:
    """Per θ coordinate: the physical coordinate's size per unit of θ (``L`` for slides)."""
    return np.array([1.0 if np.linalg.norm(t[:3]) > ZERO_ROTATION else L for tw in limbs for t in tw])


def _rows(hand: HandSpec, rows, names, factors) -> np.ndarray:
    """Unit rows over θ of linear functionals of joint coordinates (locked ones dropped)."""
    out = np.zeros((len(rows), len(names)))
    known = set(hand.coordinates)
    for i, row in enumerate(rows):
        for c, v in row.items():
            if c in names:
                k = names.index(c)
                out[i, k] = v * factors[k]
            elif c not in known:
                raise ValueError(f"cannot lock unknown joint coordinate or actuator '{c}'")
            # else: removed by ``build(locked=...)``, held at 0: the term drops
    norms = np.linalg.norm(out, axis=1)
    return out[norms > 0] / norms[norms > 0, None]


def fk(twists: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Product of exponentials ``Π exp(ξ_j θ_j)``."""
    g = np.eye(4)
    for xi, t in zip(twists, theta):
        g = g @ screws.exp6(xi * t)
    return g


def limb_jacobian(twists: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Spatial Jacobian ``(6, k)`` of a limb and its end displacement."""
    g = np.eye(4)
    J = np.zeros((6, len(twists)))
    for j, (xi, t) in enumerate(zip(twists, theta)):
        J[:, j] = screws.adjoint(g) @ xi
        g = g @ screws.exp6(xi * t)
    return J, g


def closure_matrix(model: Model, cfg: Config) -> tuple[np.ndarray, np.ndarray]:
    """Jacobian ``A`` (6m × (n+6)) of the closure equations and their residual ``r``.

    Columns: θ, then the object's spatial twist δ.  Row block i: ``J_i dθ_i − δ``; then
    the linkage couplings' rows ``C dθ`` (residual ``C θ``: the couplings are linear).
    """
    m = len(model.limbs)
    C = model.couplings
    A = np.zeros((6 * m + len(C), model.n + 6))
    r = np.zeros(6 * m + len(C))
    if len(C):
        A[6 * m :, : model.n] = C
        r[6 * m :] = C @ cfg.theta
    if not m:
        return A, r
    # every limb at once, padded with zero twists (the screen's kernels: compiled where
    # numba runs, the same floats in numpy elsewhere; limb_jacobian is the one-limb reference)
    kc = max(max(len(tw) for tw in model.limbs), 1)
    tw = np.zeros((1, m, kc, 6))
    th = np.zeros((1, m, kc))
    for i, t in enumerate(model.limbs):
        a, b = model.offsets[i], model.offsets[i + 1]
        tw[0, i, : len(t)] = t
        th[0, i, : len(t)] = cfg.theta[a:b]
    J, gl = kernels.limbs(tw, th)
    r[: 6 * m] = kernels.residual(gl, np.asarray(cfg.g, dtype=float)[None])[0]
    for i, t in enumerate(model.limbs):
        a, b = model.offsets[i], model.offsets[i + 1]
        A[6 * i : 6 * i + 6, a:b] = J[0, i, : len(t)].T
        A[6 * i : 6 * i + 6, model.n :] = -np.eye(6)
    return A, r


def advance(model: Model, cfg: Config, dx: np.ndarray) -> Config:
    """The configuration moved by ``dx`` (joint steps, then the object's twist, scaled units)."""
    theta = cfg.theta + dx[: model.n]
    g = screws.exp6(dx[model.n :]) @ cfg.g
    return Config(theta, g)


def project(model: Model, cfg: Config, max_iter: int = 60) -> Config:
    """Newton projection onto the closure manifold (minimal-norm corrections)."""
    for _ in range(max_iter):
        A, r = closure_matrix(model, cfg)
        res = float(np.abs(r).max()) if r.size else 0.0
        if res < NEWTON_TOL:
            return Config(cfg.theta, cfg.g, res)
        dx = -np.linalg.lstsq(A, r, rcond=None)[0]
        cfg = advance(model, cfg, dx)
    A, r = closure_matrix(model, cfg)
    res = float(np.abs(r).max()) if r.size else 0.0
    if res < 1e3 * NEWTON_TOL:
        return Config(cfg.theta, cfg.g, res)
    raise NumericError(f"{model.hand.source}: Newton did not reach the closure manifold (residual {res:.2e})")


def reference_config(model: Model) -> Config:
    return Config(np.zeros(model.n), np.eye(4), 0.0)






def to_palm_twists(model: Model, tw: np.ndarray) -> np.ndarray:
    """Scaled twists (rows) to palm units (linear parts times ``L``)."""
    out = np.array(tw, dtype=float).reshape(-1, 6)
    out[:, 3:] *= model.scale
    return out


def figures_at(model: Model, cfg: Config, locked=None) -> Figures:
    """Dimensions at a configuration on 𝒞; ``locked`` coordinates (default: actuated) held."""
    A, _ = closure_matrix(model, cfg)
    K = linalg.kernel(A)
    obj = linalg.row_basis(K[model.n :].T)
    rows = model.actuated_rows if locked is None else model.lock_rows(locked)
    lock_rows = np.zeros((len(rows), model.n + 6))
    if len(rows):
        lock_rows[:, : model.n] = rows
    KL = linalg.kernel(np.vstack([A, lock_rows]))
    unc = linalg.row_basis(KL[model.n :].T)
    names = tuple(model.hand.actuated if locked is None else locked)
    return Figures(
        config_dof=K.shape[1],
        object_dof=obj.shape[0],
        idle_dof=K.shape[1] - obj.shape[0],
        uncontrollable_dof=unc.shape[0],
        object_twists=to_palm_twists(model, obj),
        uncontrollable_twists=to_palm_twists(model, unc),
        locked=names,
    )


def tangent(model: Model, cfg: Config) -> np.ndarray:
    """Orthonormal basis (columns) of the closure manifold's tangent ``ker A`` at ``cfg``."""
    return linalg.kernel(closure_matrix(model, cfg)[0])


def held_twists(model: Model, K: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Object twists (rows, scaled) left when ``rows`` of θ are held at zero, over tangent ``K``.

    ``ker [A; L] = K · ker(L K)``: the same space :func:`figures_at` takes the kernel of the
    stacked matrix for, from one small SVD per locked set (what :func:`handsearch.analysis.
    actuators.actuator_sets` needs for thousands of sets at one configuration).
    """
    N = linalg.kernel(rows @ K[: model.n]) if len(rows) else np.eye(K.shape[1])
    return linalg.row_basis((K[model.n :] @ N).T)


def walk(
    model: Model, start: Config, rng: np.random.Generator, steps: int = JUDGE_WALK.steps,
    step: float = JUDGE_WALK.step,
) -> Config:
    """A random walk on 𝒞: ``steps`` tangent steps of size ``step``, each projected back."""
    cfg = start
    for _ in range(steps):
        A, _ = closure_matrix(model, cfg)
        K = linalg.kernel(A)
        if K.shape[1] == 0:
            break
        d = K @ rng.standard_normal(K.shape[1])
        d *= step / max(np.linalg.norm(d), 1e-300)
        for _shrink in range(6):
            try:
                cfg = project(model, advance(model, cfg, d))
                break
            except NumericError:
                d = d / 2
    return cfg


def regular(model: Model, cfg: Config, t: float = REG_STEP) -> bool:
    """Is ``cfg`` a regular point of 𝒞: is every direction of ``ker A`` realised?

    At a singular point (where branches of 𝒞 meet, or 𝒞 is thinner than its tangent
    space) some kernel directions do not extend to finite motion, and Newton's projection
    of a small step ``t·k`` along them moves by ``O(t)`` instead of ``O(t²)``.  Newton is
    drawn to such points, so a sample there would report a kernel larger than the
    manifold's dimension.
    """
    A, _ = closure_matrix(model, cfg)
    K = linalg.kernel(A)
    for j in range(K.shape[1]):
        for sign in (1.0, -1.0):
            try:
                moved = project(model, advance(model, cfg, sign * t * K[:, j]))
            except NumericError:
                return False
            dtheta = moved.theta - cfg.theta - sign * t * K[: model.n, j]
            if np.linalg.norm(dtheta) > REG_RATIO * t:
                return False
    return True


def sample_configs(
    model: Model, samples: int = 5, seed: int = 0, step: float = JUDGE_WALK.step,
    walk_steps: int = JUDGE_WALK.steps, max_extra: int = JUDGE_WALK.extra,
) -> tuple[Config, ...]:
    """Generic configurations on 𝒞 near the reference (seeded random tangent walks).

    A walk that ends at a singular point of 𝒞 (see :func:`regular`) walks on, up to
    ``max_extra`` further steps, until it reaches a regular point.
    """
    return tuple(c for c, _ in _sample(model, samples, seed, step, walk_steps, max_extra))


def _sample(model: Model, samples: int, seed: int, step: float, walk_steps: int,
            max_extra: int) -> list[tuple[Config, bool | None]]:
    """:func:`sample_configs`, each configuration with what the walk learnt of it: ``True``
    when :func:`regular` said so, ``None`` when it was not asked (``regular`` is a function
    of the model and the configuration alone, so :func:`figures` asks only then)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(samples):
        cfg = walk(model, reference_config(model), rng, walk_steps, step)
        known = None
        for _extra in range(max_extra):
            if regular(model, cfg):
                known = True
                break
            cfg = walk(model, cfg, rng, 1, step)
        out.append((cfg, known))
    return out


def figures(hand: HandSpec, samples: int = 5, seed: int = 0, locked=None) -> NumericFigures:
    """Generic figures of ``hand`` (the mode over sampled configurations) and the reference's."""
    model = build(hand)
    walked = _sample(model, samples, seed, JUDGE_WALK.step, JUDGE_WALK.steps, JUDGE_WALK.extra)
    configs = tuple(c for c, _ in walked)
    per = tuple(figures_at(model, c, locked) for c in configs)
    ref = figures_at(model, reference_config(model), locked)
    moved = tuple(bool(np.abs(c.theta).max(initial=0.0) > MOVED_TOL) for c in configs)
    reg = tuple(regular(model, c) if known is None else known for c, known in walked)
    # a sample whose walk could not leave the reference, or that sits on a singular locus
    # of 𝒞 (its kernel is larger than the manifold), says nothing generic
    pool = ([f for f, m, r in zip(per, moved, reg) if m and r]
            or [f for f, m in zip(per, moved) if m] or list(per))
    keys = [f.key() for f in pool]
    best = max(set(keys), key=lambda k: (keys.count(k), k[1]))
    generic = pool[keys.index(best)]
    return NumericFigures(generic=generic, reference=ref, samples=per, configs=configs, moved=moved, regular=reg)


# ------------------------------------------------------------------------ membership
def _levenberg_marquardt(f, theta: np.ndarray, max_iter: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Minimise ``|r(θ)|²`` from ``θ``; ``f(θ) -> (J, r)``.  Returns ``θ`` and its residual vector."""
    k = len(theta)
    lam = 1e-6
    J, r = f(theta)
    cost = float(r @ r)
    for _ in range(max_iter):
        if cost < 1e-28:
            break
        H = J.T @ J
        gvec = J.T @ r
        dtheta = -np.linalg.solve(H + lam * (np.eye(k) + np.diag(np.diag(H))), gvec)
        J2, r2 = f(theta + dtheta)
        c2 = float(r2 @ r2)
        if c2 < cost:
            theta, J, r, cost = theta + dtheta, J2, r2, c2
            lam = max(lam / 10, 1e-12)
            if np.linalg.norm(dtheta) < 1e-15:
                break
        else:
            lam *= 10
            if lam > 1e8:
                break
    return theta, r


def solve_limb(
    twists: np.ndarray, g: np.ndarray, theta0=None, max_iter: int = 200
) -> tuple[np.ndarray, float]:
    """Local inverse kinematics ``Π exp(ξ_j θ_j) = g`` by Levenberg–Marquardt.

    Returns the parameters found and the residual ``|log(F(θ) g⁻¹)|`` (scaled units).
    """
    k = len(twists)
    theta = np.zeros(k) if theta0 is None else np.array(theta0, dtype=float)
    ginv = screws.inv(g)
    if k == 0:
        return theta, float(np.linalg.norm(screws.log6(ginv)))

    def f(th):
        J, gi = limb_jacobian(twists, th)
        return J, screws.log6(gi @ ginv)

    theta, r = _levenberg_marquardt(f, theta, max_iter)
    return theta, float(np.linalg.norm(r))


def solve_coupled(model: Model, g: np.ndarray, max_iter: int = 200) -> tuple[np.ndarray, float]:
    """Inverse kinematics of every limb at once, with the linkage couplings ``C θ = 0``.

    The limbs share the coupled joints' motion, so they cannot be solved one by one.
    Returns ``θ`` and the largest residual: a limb's ``|log(F_i(θ_i) g⁻¹)|`` or ``|C θ|``.
    """
    ginv = screws.inv(g)
    m = len(model.limbs)
    C = model.couplings

    def f(th):
        J = np.zeros((6 * m + len(C), model.n))
        r = np.zeros(6 * m + len(C))
        for i, tw in enumerate(model.limbs):
            a, b = model.offsets[i], model.offsets[i + 1]
            Ji, gi = limb_jacobian(tw, th[a:b])
            J[6 * i : 6 * i + 6, a:b] = Ji
            r[6 * i : 6 * i + 6] = screws.log6(gi @ ginv)
        J[6 * m :] = C
        r[6 * m :] = C @ th
        return J, r

    theta, r = _levenberg_marquardt(f, np.zeros(model.n), max_iter)
    parts = [r[6 * i : 6 * i + 6] for i in range(m)] + [r[6 * m :]]
    return theta, max(float(np.linalg.norm(p)) for p in parts)


def _limb_jacobians(tw: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`limb_jacobian` over rows: twists ``(R, k, 6)``, values ``(R, k)``."""
    J, g = kernels.limbs(tw[:, None], theta[:, None])  # the screen's kernels (one limb each)
    return np.swapaxes(J[:, 0], 1, 2), g[:, 0]


def solve_limbs(twists: np.ndarray, G: np.ndarray, max_iter: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """:func:`solve_limb` for many problems at once, one Levenberg–Marquardt per row.

    ``twists`` ``(R, k, 6)`` (limbs padded with zero twists: a zero column only adds a
    decoupled, damped coordinate that stays 0) and targets ``G`` ``(R, 4, 4)``, every
    row solved from ``θ = 0`` with its own damping and stopping rules, as the scalar
    solver.  Returns ``θ`` ``(R, k)`` and the residuals ``(R,)`` (scaled units).

    Examples
    --------
    >>> tw = np.array([[[0, 0, 1, 0, 0, 0], [0, 0, 1, 0, -1, 0]]], dtype=float)
    >>> G = fk(tw[0], [0.2, 0.1])[None]
    >>> theta, res = solve_limbs(tw, G)
    >>> bool(res[0] < 1e-12), np.round(theta, 6).tolist()
    (True, [[0.2, 0.1]])
    """
    tw = np.asarray(twists, dtype=float)
    G = np.asarray(G, dtype=float)
    R, k, _ = tw.shape
    theta = np.zeros((R, k))
    Ginv = batched.inv_batch(G)
    if k == 0 or R == 0:
        return theta, np.linalg.norm(batched.log6_batch(Ginv), axis=-1) if R else np.zeros(0)
    lam = np.full(R, 1e-6)
    J, gi = _limb_jacobians(tw, theta)
    r = kernels.residual(gi[:, None], G)
    cost = (r * r).sum(-1)
    active = np.ones(R, bool)
    eye = np.eye(k)
    for _ in range(max_iter):
        active &= cost >= 1e-28
        idx = np.flatnonzero(active)
        if not len(idx):
            break
        Ja = J[idx]
        Jt = np.swapaxes(Ja, 1, 2)
        H = Jt @ Ja
        gvec = (Jt @ r[idx][..., None])[..., 0]
        diag = np.einsum("rkk->rk", H)
        M = H + lam[idx, None, None] * (eye + diag[:, :, None] * eye)
        dtheta = -np.linalg.solve(M, gvec[..., None])[..., 0]
        th2 = theta[idx] + dtheta
        J2, gi2 = _limb_jacobians(tw[idx], th2)
        r2 = kernels.residual(gi2[:, None], G[idx])
        c2 = (r2 * r2).sum(-1)
        better = c2 < cost[idx]
        b = idx[better]
        theta[b], J[b], r[b], cost[b] = th2[better], J2[better], r2[better], c2[better]
        lam[b] = np.maximum(lam[b] / 10, 1e-12)
        active[idx[better & (np.linalg.norm(dtheta, axis=1) < 1e-15)]] = False
        w = idx[~better]
        lam[w] *= 10
        active[w[lam[w] > 1e8]] = False
    return theta, np.sqrt(cost)


def member_residual(model: Model, g: np.ndarray):
    """Largest limb residual of reaching object displacement ``g`` (scaled units).

    ``g`` ``(4, 4)`` gives a float (scalar solver); a stack ``(N, 4, 4)`` gives the ``(N,)``
    residuals, every limb and displacement solved in one batch (:func:`solve_limbs`).
    Limbs tied by linkage couplings are solved all at once (:func:`solve_coupled`).
    """
    g = np.asarray(g, dtype=float)
    if len(model.couplings):  # linkage couplings tie the limbs: solved together
        if g.ndim == 2:
            return solve_coupled(model, g)[1]
        return np.array([solve_coupled(model, x)[1] for x in g])
    if g.ndim == 2:
        return max(solve_limb(tw, g)[1] for tw in model.limbs)
    N, m = len(g), len(model.limbs)
    if m == 0 or N == 0:
        return np.zeros(N)
    k = max(len(tw) for tw in model.limbs)
    tw = np.zeros((m, k, 6))
    for i, t in enumerate(model.limbs):
        tw[i, : len(t)] = t
    _, res = solve_limbs(np.repeat(tw, N, axis=0), np.tile(g, (m, 1, 1)))
    return res.reshape(m, N).max(0)


def to_scaled_displacement(model: Model, g) -> np.ndarray:
    out = np.array(g, dtype=float)
    out[:3, 3] = out[:3, 3] / model.scale
    return out


def contains(hand: HandSpec, g, tol: float = FINITE_TOL) -> tuple[bool, float]:
    """Finite membership: can the object reach displacement ``g`` (4x4, palm units)?

    A local test near the reference (every limb solved from its reference pose).
    """
    model = build(hand)
    res = member_residual(model, to_scaled_displacement(model, g))
    return res < tol, res


# --------------------------------------------------------------------------- reposing
