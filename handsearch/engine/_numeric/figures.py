"""Figures on the closure manifold: dimensions at a configuration, generic samples, the mode."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from handsearch.core import linalg
from handsearch.core.tolerances import JUDGE_WALK, MOVED_TOL, REG_RATIO, REG_STEP
from handsearch.engine._numeric.closure import advance, closure_matrix, project, reference_config
from handsearch.engine._numeric.model import Config, Model, build
from handsearch.errors import NumericError
from handsearch.model.spec import HandSpec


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
