"""Fuzzing the file loaders and the motion-expression parser.

Whatever the input -- arbitrary text, a valid file with one subtree replaced by junk, or
a random token soup in the expression grammar -- the only exceptions allowed are the
project's own :class:`~handsearch.errors.HandsearchError` subclasses (which the CLI turns
into one stderr line), and each input is handled within the hypothesis deadline.
"""

from __future__ import annotations

import copy
import os
from datetime import timedelta

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from handsearch.algebra import expr
from handsearch.design import space
from handsearch.errors import HandsearchError
from handsearch.model import handfile, reader
from tests.paths import ROOT as REPO

DEADLINE = timedelta(milliseconds=500)  # per input, generous for a loaded 2-core machine
#: examples per test; FUZZ_EXAMPLES=5000 for a long local hunt
FUZZ = settings(
    max_examples=int(os.environ.get("FUZZ_EXAMPLES", "150")), deadline=DEADLINE,
    suppress_health_check=[HealthCheck.too_slow], derandomize=not os.environ.get("FUZZ_EXAMPLES")
)

ROOT = REPO / "search_spaces"
HAND = reader.read_mapping(ROOT / "hands" / "3F-2UR1RR.yaml")
SPACE = reader.read_mapping(ROOT / "quickstart.yaml")
HAND_3RR = handfile.load_hand(ROOT / "hands" / "3F-3RR.yaml")

# scalars a file can hold: what YAML/TOML produce, plus the loaders' exact-decimal marker
_words = st.sampled_from(
    ["R", "U", "P", "H", "C", "S", "point", "rigid", "soft", "sliding", "x", "-y", "z", "A1", "B1",
     "C1", "O", "1/3", "1/0", "1e400", "1e-400", "nan", "-inf", "", " ", "circle", "opposed",
     "tangential", "parallel", "all", "budget", "chosen", "twist", "R(O,z)", "U1.2", "f1"]
)
_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    _words,
    _words.map(reader.DecimalText),
    st.decimals(allow_nan=True, allow_infinity=True),
)
_values = st.recursive(
    _scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.dictionaries(st.one_of(_words, st.text(max_size=6), st.integers()), inner, max_size=4),
    ),
    max_leaves=12,
)


def _paths(tree, prefix=()):
    """Every key path of a nested mapping/list (the root included)."""
    yield prefix
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from _paths(v, (*prefix, i))


@st.composite
def _mutated(draw, base):
    """``base`` with one subtree replaced by junk (or a key deleted, or a key added)."""
    tree = copy.deepcopy(base)
    paths = list(_paths(tree))
    path = draw(st.sampled_from(paths[1:]))
    parent = tree
    for k in path[:-1]:
        parent = parent[k]
    action = draw(st.sampled_from(["replace", "replace", "delete", "add"]))
    if action == "delete":
        del parent[path[-1]]
    elif action == "add" and isinstance(parent, dict):
        parent[draw(st.one_of(_words, st.text(max_size=6)))] = draw(_values)
    else:
        parent[path[-1]] = draw(_values)
    return tree


def _only_own_errors(fn, *args):
    try:
        fn(*args)
    except HandsearchError as exc:
        msg = str(exc)
        assert "\n" not in msg, f"error message spans lines: {msg!r}"


# ------------------------------------------------------------------------------ hands
@FUZZ
@given(st.text(max_size=300))
def test_hand_yaml_text(text):
    _only_own_errors(handfile.loads, text, "f.yaml")


@FUZZ
@given(st.text(max_size=300))
def test_hand_toml_text(text):
    _only_own_errors(handfile.loads, text, "f.toml", True)


@FUZZ
@given(_mutated(HAND))
def test_hand_mutated(tree):
    _only_own_errors(handfile.hand_from_mapping, tree, "f.yaml")


@FUZZ
@given(_values)
def test_hand_any_value(tree):
    _only_own_errors(handfile.hand_from_mapping, tree, "f.yaml")


@FUZZ
@given(_mutated(HAND))
def test_hand_round_trip_through_yaml(tree):
    """A mutated hand written back to YAML text and read again: same rule."""
    import yaml

    try:
        text = yaml.safe_dump(tree)
    except yaml.YAMLError:
        return
    _only_own_errors(handfile.loads, text, "f.yaml")


# ----------------------------------------------------------------------------- spaces
@FUZZ
@given(st.text(max_size=300))
def test_space_text(text):
    _only_own_errors(space.loads, text, "s.yaml")


@FUZZ
@given(_mutated(SPACE))
def test_space_mutated(tree):
    _only_own_errors(space.space_from_mapping, tree, "s.yaml")


# ------------------------------------------------------------------------ expressions
_TOKENS = [
    "R", "T", "H", "C", "T2", "T3", "G", "Y", "S", "X", "D", "I", "S2", "(", ")", "{", "}", "[", "]",
    ",", "*", "·", "C1", "C2", "C3", "A1", "B3", "O", "x", "-y", "z", "c1c2", "c1c1", "0", "1", "-2.5",
    "1/3", "1/0", "1e400", "1e-400", "1e999999", "(0,0,0)", "(1e-30,0,0)", "(1,2,3)", " ", "\n", "q",
]


@FUZZ
@given(st.lists(st.sampled_from(_TOKENS), max_size=14).map("".join))
def test_expression_token_soup(text):
    _only_own_errors(expr.parse, text, HAND_3RR)


@FUZZ
@given(st.text(max_size=60))
def test_expression_any_text(text):
    _only_own_errors(expr.parse, text, HAND_3RR)
    _only_own_errors(expr.parse, text, None)


@pytest.mark.parametrize(
    "text",
    ["R(O, (1e400, 0, 0))", "T((1e-400, 0, 0))", "H(O, z, 1e999999999)", "R((1e999999,0,0), z)",
     "T((1e-30, 0, 0))", "R(C1, c1c1)", "S2(O, z, (0, 0, 5))"],
)
def test_expression_degenerate_numbers(text):
    with pytest.raises(HandsearchError):
        expr.parse(text, HAND_3RR)
