"""The scaled screw model of a hand, configurations ``(θ, g)``, and limb kinematics."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from handsearch.core import linalg, screws
from handsearch.core.tolerances import ZERO_ROTATION
from handsearch.model.spec import CouplingType, HandSpec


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
