"""handsearch: what can an object held in a robot hand's fingertips do?

Hervé-group analysis of hands (object DOF, motion composition, uncontrollable motion,
checked numerically on the finite manifold) and a design-space search over layouts.

The public Python API is this module's functions; they return the same frozen results
the command line prints (each with ``.to_dict()``, the JSON of ``--json``), and tables as
pandas DataFrames.  A hand may be given as a :class:`~handsearch.model.spec.HandSpec` or
as the path of a hand file.  Nothing heavy is imported until a function is called.

Examples
--------
>>> import handsearch
>>> hand = handsearch.load_hand("search_spaces/hands/2F-2RR.yaml")
>>> res = handsearch.analyze(hand)
>>> res.object_dof, res.motion, res.motion_verdict
(4, '{G(y)}·{R(C1, c1c2)}', 'finite')
>>> handsearch.check(hand, "G(y)*R(C1,c1c2)").verdict
'finite'
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover - types only
    from handsearch.algebra.subgroups import Product
    from handsearch.analysis.actuators import ActuatorReport
    from handsearch.analysis.analyze import AnalysisResult, ClaimCheck
    from handsearch.design.exhaustive import RunSummary
    from handsearch.design.search import SearchResult
    from handsearch.design.space import Space
    from handsearch.model.spec import HandSpec

def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("handsearch")
    except PackageNotFoundError:  # a source tree that was never installed
        return "0+unknown"


__version__ = _version()  #: the installed package's version (pyproject.toml, one place)
__all__ = [
    "__version__",
    "actuator_sets",
    "analyze",
    "check",
    "enumerate_space",
    "import_urdf",
    "load_hand",
    "load_space",
    "parse_motion",
    "search",
]


def _hand(hand: HandSpec | str | Path) -> HandSpec:
    return load_hand(hand) if isinstance(hand, (str, Path)) else hand


def load_hand(path: str | Path) -> HandSpec:
    """Load and validate a hand file (YAML or TOML; schema in ``search_spaces/README.md``).

    >>> load_hand("search_spaces/hands/3F-3RR.yaml").actuated
    ('A1', 'B1', 'A2', 'B2', 'A3', 'B3')
    """
    from handsearch.model.handfile import load_hand as _load

    return _load(path)


def analyze(hand: HandSpec | str | Path, seed: int = 0, samples: int = 5) -> AnalysisResult:
    """What ``handsearch analyze`` reports: DOF, composition, uncontrollable motion, derivation.

    >>> r = analyze("search_spaces/hands/2F-2RR.yaml")
    >>> r.uncontrollable_dof, r.uncontrollable_motion, r.to_dict()["cgk_mobility"]
    (1, '{R(C1, c1c2)}', 4)
    """
    from handsearch.analysis.analyze import analyze as _analyze

    return _analyze(_hand(hand), seed=seed, samples=samples)


def actuator_sets(hand: HandSpec | str | Path, size: int, seed: int = 0) -> ActuatorReport:
    """What ``handsearch actuators --size K`` reports: the K-subsets of joints rigid when locked.

    >>> rep = actuator_sets("search_spaces/hands/2F-2RR.yaml", 3)
    >>> rep.total, len(rep.rigid), rep.not_rigid[0]["uncontrollable_dof"]
    (4, 0, 1)
    """
    from handsearch.analysis.actuators import actuator_sets as _sets

    return _sets(_hand(hand), size, seed=seed)


def parse_motion(text: str, hand: HandSpec | str | Path) -> Product:
    """A motion expression (``{G(y)}·{R(C1, c1c2)}`` or ``G(y)*R(C1,c1c2)``) for a hand.

    >>> str(parse_motion("T(z)*R(C3,y)", "search_spaces/hands/3F-3RR.yaml"))
    '{T(z)}·{R(C3, y)}'
    """
    from handsearch.algebra.expr import parse

    return parse(text, _hand(hand))


def check(
    hand: HandSpec | str | Path, motion: str | Product, locked: bool = False, seed: int = 0
) -> ClaimCheck:
    """What ``handsearch check --motion`` reports: is the object's motion set that product?

    ``locked`` tests a claim about the uncontrollable motion (actuated joints locked).  The
    fields (``verdict``, ``object_dof`` …) are the reference pose's; at a singular
    reference ``generic`` holds the answer where ``analyze`` takes its composition.

    >>> r = check("search_spaces/hands/3F-3RR.yaml", "{T(z)}·{R(C3, y)}·{R(C1, c1c2)}")
    >>> r.verdict, r.claimed_dim, r.object_dof
    ('first-order', 3, 3)
    """
    from handsearch.analysis.analyze import check_claim

    h = _hand(hand)
    return check_claim(h, motion, seed=seed, locked=h.actuated if locked else ())


def load_space(path: str | Path) -> Space:
    """Load and validate a design-space file (schema in ``search_spaces/README.md``).

    >>> sp = load_space("search_spaces/quickstart.yaml")
    >>> sp.name, [p.name for p in sp.primitives]
    ('quickstart', ['twist', 'lift', 'roll', 'writing'])
    """
    from handsearch.design.space import load_space as _load

    return _load(path)


def enumerate_space(space: str | Path, out: str | Path | None = None, **options) -> RunSummary:
    """What ``handsearch enumerate`` does: every layout screened, ranked, the top judged.

    Writes the run folder (default ``results/<space name>/``) and returns its summary; the
    ranked table is ``.table`` (a pandas DataFrame), the figures ``.to_dict()``.
    ``options`` are those of :func:`handsearch.design.exhaustive.enumerate_space` (``jobs``,
    ``top``, ``seed``, ``limit``, ``progress``, ``judge_limit``, ``time_limit`` …), with its
    defaults: this is that function.

    >>> import tempfile
    >>> run = enumerate_space("search_spaces/quickstart.yaml", out=tempfile.mkdtemp(), top=3)
    >>> list(run.table["rank"].head(3)), run.to_dict()["counts"]["screened"]
    ([1, 2, 3], 36)
    """
    from handsearch.design.exhaustive import enumerate_space as _enumerate

    return _enumerate(space, out, **options)


def search(
    space: str | Path, trials: int | None = None, seed: int | None = None, out: str | Path | None = None,
    **options,
) -> SearchResult:
    """What ``handsearch search`` does: a guided (optuna) search, resumable, ranked by the judge.

    Returns the optuna study (``.study``) and the ranked table (``.table``, a DataFrame);
    ``options`` are those of :func:`handsearch.design.search.search` (``sampler``,
    ``timeout``, ``storage``, ``jobs`` …).  Re-running with the same ``out`` continues the study.

    >>> import tempfile
    >>> res = search("search_spaces/quickstart.yaml", trials=8, seed=1, out=tempfile.mkdtemp(), report=False)
    >>> len(res.study.trials), list(res.table.columns[:2])
    (8, ['rank', 'place'])
    """
    from handsearch.design.search import search as _search

    return _search(space, trials=trials, seed=seed, out=out, **options)


def import_urdf(path: str | Path, palm: str, tips, **options) -> HandSpec:
    """A hand from a URDF (or MJCF) file through Pinocchio, as ``handsearch import-urdf`` writes it.

    ``options``: ``q`` (joint values), ``tip_offset``, ``contact`` … of
    :func:`handsearch.model.urdf.import_text`.

    >>> import pathlib, tempfile
    >>> urdf = pathlib.Path(tempfile.mkdtemp()) / "one.urdf"
    >>> _ = urdf.write_text('''<robot name="one"><link name="palm"/><link name="l1"/><link name="tip"/>
    ... <joint name="j1" type="revolute"><parent link="palm"/><child link="l1"/><axis xyz="0 1 0"/>
    ...   <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    ... <joint name="t" type="fixed"><parent link="l1"/><child link="tip"/><origin xyz="0 0 0.05"/></joint>
    ... </robot>''')
    >>> hand = import_urdf(urdf, "palm", ["tip"])
    >>> [j.name for j in hand.joints], hand.fingers[0].contact.type.value
    (['j1'], 'point')
    """
    from handsearch.model.urdf import import_hand

    return import_hand(path, palm, list(tips), **options)
