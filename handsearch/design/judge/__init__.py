"""The judge (stage 5 of design/: space → layouts → screen → ranking → **judge** → export →
exhaustive | search): a ranked row's figures by the numeric judge (generic configurations,
finite primitive checks; ``stage = 'verified'``), then, for the final top, the full
symbolic analysis (``stage = 'full'``: motion, verdict, uncontrollable motion); for a space
that asks for them, the ranges within the joint limits (:mod:`~handsearch.design.judge.ranges`),
of the judged rows and of a search's trials.
"""

from __future__ import annotations

from handsearch.design.judge._scores import full_scores, judge_scores, trial_workspaces

__all__ = ["full_scores", "judge_scores", "trial_workspaces"]
