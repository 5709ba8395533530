"""Reading and keeping a search's study: its configuration, the trials' slots and retry
chains, the rows and parameters of the distinct layouts."""

from __future__ import annotations

import warnings

import numpy as np
import optuna
from optuna.trial import TrialState

from handsearch.core import kernels
from handsearch.design.screen import SCREEN_VERSION
from handsearch.design.search._optuna.storage import (
    REDRAWN_ATTR,
    RETRY_ATTR,
    SLOT_ATTR,
    Store,
)
from handsearch.design.search.objectives import directions, objective_names
from handsearch.design.search.params import Layout, Plan, suggest_layout
from handsearch.design.space import Space
from handsearch.errors import HandsearchError

__all__ = ["CONFIG_ATTR", "FIGURE_ATTRS", "distinct_rows", "figure_attrs", "first_trials", "fixed_layout",
           "free_slots", "metric_names", "open_study", "over_cap", "params_by_key", "slot_seed", "study_config"]


CONFIG_ATTR = "handsearch"  #: study user attribute: what must match to continue a study


def slot_seed(seed: int, slot: int, others: int) -> int:
    return int(np.random.SeedSequence([seed, slot, others]).generate_state(1)[0] & 0x7FFFFFFF)


def free_slots(trials, complete: int, batch: int) -> list[int]:
    """Slots (logical trial numbers) of the first batch, from the one holding the
    ``complete``-th trial on, that no trial holds (complete, running or queued)."""
    taken = {t.user_attrs.get(SLOT_ATTR) for t in trials
             if t.state in (TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING)}
    b = complete // batch
    while True:
        free = [s for s in range(b * batch, (b + 1) * batch) if s not in taken]
        if free:
            return free
        b += 1


# ------------------------------------------------------------------------- the study
def study_config(space: Space, seed: int, sampler: str, batch: int, top: int, local: bool = True) -> dict:
    return {"space_sha256": space.digest, "seed": seed, "sampler": sampler, "batch": batch, "top": top,
            "objectives": objective_names(space), "directions": directions(space), "local": local,
            "screen": SCREEN_VERSION, "kernels": kernels.path()}


#: the figures of a row each told as its own numeric user attribute (optuna-dashboard's trial
#: table, parallel coordinates and importances read them; the ``row`` JSON stays for the report)
FIGURE_ATTRS = ("object_dof", "controllable_dof", "uncontrollable_dof", "primitives_met", "n_actuators",
                "dexterity", "verified")


def figure_attrs(row: dict) -> dict[str, float | int]:
    """The :data:`FIGURE_ATTRS` of a row that hold a number (``verified``: 0/1; missing and NaN
    ones are left out)."""
    out: dict = {}
    for c in FIGURE_ATTRS:
        v = row.get(c)
        if isinstance(v, (bool, np.bool_)):  # 0/1: the dashboard sorts and plots numbers only
            out[c] = int(v)
        elif isinstance(v, (int, float, np.integer, np.floating)) and np.isfinite(v):
            out[c] = int(v) if isinstance(v, (int, np.integer)) else float(v)
    return out


def metric_names(space: Space) -> list[str]:
    """The objectives' names shown by optuna-dashboard (``Study.set_metric_names``): the
    objective columns, or for the one ``rank_by`` score a name saying it is encoded."""
    if not space.objectives:
        return ["score (rank_by encoded)"]
    return [k.column for k in space.objectives]


def _set_metric_names(study: optuna.Study, names: list[str]) -> None:
    """Name the objectives once (idempotent: a resume or another worker finds them set)."""
    if study.metric_names == names:
        return
    with warnings.catch_warnings():  # experimental in optuna
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        study.set_metric_names(names)


def open_study(st: Store, name: str, space: Space, text: str, config: dict, toml: bool) -> optuna.Study:
    try:
        study = optuna.create_study(study_name=name, storage=st.storage, directions=config["directions"],
                                    load_if_exists=True)
    except ValueError as exc:  # directions differ from the stored study's
        raise HandsearchError(f"study {name!r} in {st.label}: {exc}") from None
    old = study.user_attrs.get(CONFIG_ATTR)
    if old is None:
        study.set_user_attr(CONFIG_ATTR, config)
        study.set_user_attr("space_text", text)
        study.set_user_attr("space_source", space.source)
        study.set_user_attr("space_toml", toml)
    elif old != config:
        diff = ", ".join(f"{k} {old.get(k)!r} (now {v!r})" for k, v in config.items() if old.get(k) != v)
        hint = (" (the screen's kernel path: numba gives 'compiled', HANDSEARCH_KERNELS=numpy forces 'numpy')"
                if old.get("kernels") != config.get("kernels") else "")
        raise HandsearchError(f"study {name!r} in {st.label} was started with another {diff}{hint}: "
                              "run with the same settings to continue it, or give --study NAME or --out DIR")
    _set_metric_names(study, metric_names(space))
    return study


def _logical(t) -> tuple[int, int]:
    """A trial's place in the run: its slot (kept by a retry), then its number."""
    return (t.user_attrs.get(SLOT_ATTR, -1 - t.number), t.number)


def first_trials(done) -> dict[str, optuna.trial.FrozenTrial]:
    """Per key, the completed trial of the lowest slot that drew it (the same after a kill and
    resume: the trial number of a retry is not)."""
    out: dict = {}
    for t in done:
        k = t.user_attrs.get("key")
        if k is not None and (k not in out or _logical(t) < _logical(out[k])):
            out[k] = t
    return out


def distinct_rows(study: optuna.Study) -> tuple[dict[str, dict], dict[str, int], int]:
    """Rows of the distinct layouts of a study, the slot (logical trial number) of the first
    trial that drew each, and the number of completed trials."""
    rows: dict[str, dict] = {}
    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    for t in done:
        k = t.user_attrs.get("key")
        if k is not None and k not in rows and "row" in t.user_attrs:
            rows[k] = t.user_attrs["row"]
    first = {k: _logical(t)[0] for k, t in first_trials(done).items()}
    return rows, first, len(done)


def fixed_layout(plan: Plan, params: dict) -> Layout:
    return suggest_layout(optuna.trial.FixedTrial(params), plan)


def _root(t, by_number: dict) -> int:
    """The number of the first trial of ``t``'s retry chain (``t`` itself when not a retry)."""
    seen = set()
    while t.number not in seen:
        seen.add(t.number)
        first = t.system_attrs.get("failed_trial", t.user_attrs.get(RETRY_ATTR))
        if first is None or first not in by_number:
            return t.number
        t = by_number[first]
    return t.number


def over_cap(study, tr, cap: int) -> bool:
    """The study-wide trial cap: ``tr`` is beyond it when ``cap`` *places* that come before
    its own are taken.

    A place is a trial's retry chain, numbered by its first trial: a retry takes the place of
    the trial it repeats (so a worker killed mid-trial has its trials retried even when other
    workers asked fresh trials meanwhile), and a trial failed as stale holds its place until
    its retry is queued.  Trials failed over the cap, or failed to be drawn afresh
    (:data:`~handsearch.design.search._optuna.storage.REDRAWN_ATTR`), hold none.
    """
    everything = study.get_trials(deepcopy=False)
    by_number = {t.number: t for t in everything}
    mine = _root(by_number.get(tr.number, tr), by_number)
    held = set()
    for t in everything:
        if t.number == tr.number:
            continue
        if t.state == TrialState.FAIL and (t.user_attrs.get("over_cap") or t.user_attrs.get(REDRAWN_ATTR)):
            continue
        if t.state in (TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING, TrialState.FAIL):
            r = _root(t, by_number)
            if r < mine:
                held.add(r)
    return len(held) >= cap


def params_by_key(done) -> dict[str, dict]:
    """Per key, the parameters of :func:`first_trials`' trial: several parameter sets can give
    one canonical layout (palm symmetries), and this choice -- with what is built from it,
    the judge's hand and the local moves -- is the same after a kill and resume."""
    return {k: t.params for k, t in first_trials(done).items()}
