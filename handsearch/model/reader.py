"""The exact-number reader of hand and design-space files (YAML or TOML).

Numbers written exactly (integers, decimals, fractions as strings such as ``"1/3"``) are
kept exact as :class:`fractions.Fraction`; floats stay floats.  Every rule broken raises a
:class:`~handsearch.errors.SpecError` naming the file, the key path and the rule.  The
hand schema (:mod:`handsearch.model.handfile`) and the design-space schema
(:mod:`handsearch.design.space`) are both read through these functions.

Examples
--------
>>> data = parse_text("point: [0, 0.5, '1/3']", "demo.yaml")
>>> [parse_number(x, "demo.yaml", "point") for x in data["point"]]
[Fraction(0, 1), Fraction(1, 2), Fraction(1, 3)]
>>> parse_axis("w", "demo.yaml", "axis")
Traceback (most recent call last):
...
handsearch.errors.SpecError: demo.yaml: axis: must be one of x, y, z, -x, -y, -z or a 3-vector, got 'w'
"""

from __future__ import annotations

import difflib
import math
import tomllib
from decimal import Decimal, InvalidOperation
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from handsearch.errors import SpecError
from handsearch.model.spec import ContactType, Num, Vec, as_float

__all__ = [
    "AXES",
    "MAX_MAGNITUDE",
    "MIN_AXIS_NORM",
    "MIN_MAGNITUDE",
    "DecimalText",
    "check_keys",
    "parse_axis",
    "parse_contact_type",
    "parse_number",
    "parse_text",
    "parse_vector",
    "read_mapping",
    "read_text",
    "show",
    "suggest",
    "unknown_key",
]

#: largest magnitude a number in a file may have (lengths in mm: a thousand kilometres);
#: beyond it float64 geometry loses every digit of a fingertip-sized feature, and past
#: 1e308 it overflows
MAX_MAGNITUDE = 1e9
#: smallest non-zero magnitude of a number written as a decimal (1e-999999 as a Fraction
#: would take forever to build)
MIN_MAGNITUDE = 1e-20
#: smallest norm of an axis vector (shorter ones cannot be normalised reliably)
MIN_AXIS_NORM = 1e-9


AXES = {
    "x": (1, 0, 0),
    "y": (0, 1, 0),
    "z": (0, 0, 1),
    "-x": (-1, 0, 0),
    "-y": (0, -1, 0),
    "-z": (0, 0, -1),
}


class _ExactLoader(yaml.SafeLoader):
    """YAML loader that keeps decimals as exact strings (turned into Fractions later)."""


def _float_as_decimal(loader, node):
    text = loader.construct_scalar(node)
    if text.strip().lower().lstrip("+-") in (".nan", ".inf"):
        return loader.construct_yaml_float(node)  # NaN / inf: rejected as not finite later
    return DecimalText(text)


class DecimalText(str):
    """Marker for a YAML float scalar, kept as its source text."""


_ExactLoader.add_constructor("tag:yaml.org,2002:float", _float_as_decimal)


def read_mapping(path: str | Path) -> dict[str, Any]:
    """Parse a YAML or TOML file into a mapping, numbers kept as written."""
    p = Path(path)
    src = str(path)
    return parse_text(read_text(p, src), src, toml=p.suffix.lower() == ".toml")


def read_text(p: Path, src: str) -> str:
    """The UTF-8 text of a file, or a one-line :class:`SpecError` saying why not."""
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise SpecError(src, "", "file not found") from None
    except IsADirectoryError:
        raise SpecError(src, "", "is a directory, not a file") from None
    except PermissionError:
        raise SpecError(src, "", "cannot read file: permission denied") from None
    except OSError as exc:
        raise SpecError(src, "", f"cannot read file: {(exc.strerror or str(exc)).lower()}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SpecError(
            src, "", f"is not a UTF-8 text file (byte 0x{data[exc.start]:02x} at offset {exc.start})"
        ) from None


def parse_text(text: str, source: str, toml: bool = False) -> dict[str, Any]:
    """Parse YAML (or TOML) text into a mapping; every failure is a one-line SpecError."""
    kind = "TOML" if toml else "YAML"
    try:
        if toml:
            data = tomllib.loads(text, parse_float=Decimal)
        else:
            data = yaml.load(text, Loader=_ExactLoader)
    except RecursionError:
        raise SpecError(source, "", f"is not valid {kind}: nested too deeply") from None
    except (tomllib.TOMLDecodeError, yaml.YAMLError, ValueError, TypeError, OverflowError) as exc:
        # ValueError/TypeError/OverflowError: PyYAML's constructors (a timestamp such as
        # 2001-13-01, a malformed !!binary) raise them instead of a YAMLError
        msg = " ".join(str(exc).split())
        raise SpecError(source, "", f"is not valid {kind}: {msg}") from None
    if data is None:
        raise SpecError(source, "", "must hold a mapping at top level, got nothing (the file is empty)")
    if not isinstance(data, dict):
        raise SpecError(source, "", f"must hold a mapping at top level, got {show(data)}")
    return data


def show(v: Any) -> str:
    """A value as the file wrote it, for error messages."""
    if isinstance(v, (DecimalText, Decimal)):
        return str(v)
    if isinstance(v, list):
        return "[" + ", ".join(show(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {show(x)}" for k, x in v.items()) + "}"
    if isinstance(v, str):
        return repr(v)
    return str(v)


def parse_number(v: Any, source: str, key: str) -> Num:
    """An exact Fraction for ints, decimals and ``"p/q"`` strings; a float otherwise."""
    if isinstance(v, bool):
        raise SpecError(source, key, f"must be a number, got {show(v)}")
    if isinstance(v, int):
        return _bounded(Fraction(v), v, source, key)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise SpecError(source, key, f"must be a finite number, got {v}")
        return _bounded(v, v, source, key)
    if isinstance(v, (str, Decimal)):
        s = str(v).strip()
        try:
            d = Decimal(s) if "/" not in s else None
        except InvalidOperation:
            d = None
        if d is not None:
            if not d.is_finite():
                raise SpecError(source, key, f"must be a finite number, got {s}")
            if d.adjusted() > 20:  # far beyond MAX_MAGNITUDE: do not build a huge Fraction
                raise SpecError(source, key, f"must be at most {MAX_MAGNITUDE:g} in magnitude, got {s}")
            if d != 0 and d.adjusted() < math.log10(MIN_MAGNITUDE):
                raise SpecError(source, key, f"must be 0 or at least {MIN_MAGNITUDE:g} in magnitude, got {s}")
            return _bounded(Fraction(d), s, source, key)
        try:
            if len(s) > 200:
                raise ValueError(s)
            q = Fraction(s)
        except (ValueError, ZeroDivisionError):
            raise SpecError(
                source, key, f"must be a number (integer, decimal or fraction 'p/q'), got {show(v)}"
            ) from None
        return _bounded(q, s, source, key)
    raise SpecError(source, key, f"must be a number, got {show(v)}")


def _bounded(x: Num, shown: Any, source: str, key: str) -> Num:
    if abs(x) > MAX_MAGNITUDE:
        text = str(shown)
        text = text if len(text) <= 40 else text[:20] + "…" + text[-8:]
        raise SpecError(source, key, f"must be at most {MAX_MAGNITUDE:g} in magnitude, got {text}")
    return x


def parse_vector(v: Any, source: str, key: str) -> Vec:
    if not isinstance(v, list) or len(v) != 3:
        raise SpecError(source, key, f"must be a list of 3 numbers, got {show(v)}")
    return tuple(parse_number(x, source, f"{key}[{i}]") for i, x in enumerate(v))  # type: ignore[return-value]


def parse_axis(v: Any, source: str, key: str) -> Vec:
    """An axis: ``x``, ``y``, ``z``, ``-x``, ``-y``, ``-z`` or a non-zero 3-vector."""
    if isinstance(v, str) and not isinstance(v, DecimalText):
        s = v.strip()
        if s in AXES:
            return tuple(Fraction(c) for c in AXES[s])  # type: ignore[return-value]
        raise SpecError(
            source, key, f"must be one of x, y, z, -x, -y, -z or a 3-vector, got {show(v)}"
        )
    vec = parse_vector(v, source, key)
    if all(c == 0 for c in vec):
        raise SpecError(source, key, f"must be a non-zero 3-vector, got {show(v)}")
    if float(np.linalg.norm(as_float(vec))) < MIN_AXIS_NORM:
        raise SpecError(source, key, f"must be a non-zero 3-vector of norm at least {MIN_AXIS_NORM:g}, got {show(v)}")
    return vec


def suggest(word: Any, choices) -> str:
    """``" (did you mean 'X'?)"`` for the closest of ``choices`` to ``word``, else ``""``.

    Examples
    --------
    >>> suggest("actuate", ["actuated", "fingers"])
    " (did you mean 'actuated'?)"
    >>> suggest("r", ["R", "P"])
    " (did you mean 'R'?)"
    >>> suggest("wobble", ["actuated", "fingers"])
    ''
    """
    w = str(word)
    by_fold = {str(c).casefold(): str(c) for c in choices}
    if w.casefold() in by_fold:
        return f" (did you mean '{by_fold[w.casefold()]}'?)"
    close = difflib.get_close_matches(w.casefold(), list(by_fold), n=1, cutoff=0.6)
    return f" (did you mean '{by_fold[close[0]]}'?)" if close else ""


def unknown_key(k: Any, allowed) -> str:
    """The rule for an unknown key: the closest allowed key, then all of them."""
    return f"unknown key{suggest(k, allowed)} (expected one of {', '.join(sorted(allowed))})"


def parse_contact_type(v: Any, source: str, key: str) -> ContactType:
    """A contact type word (``point``, ``rigid``, ``sliding``, ``soft``)."""
    try:
        return ContactType(str(v).strip())
    except ValueError:
        words = [t.value for t in ContactType]
        raise SpecError(source, key, f"must be one of {', '.join(words)}{suggest(v, words)}, got {show(v)}") from None


def check_keys(
    d: Any, allowed: set[str], source: str, key: str, required: set[str] | frozenset[str] = frozenset()
) -> dict:
    """``d`` itself if it is a mapping with only ``allowed`` keys and every ``required`` one."""
    if not isinstance(d, dict):
        raise SpecError(source, key, f"must be a mapping, got {show(d)}")
    for k in d:
        if k not in allowed:
            raise SpecError(source, f"{key}.{k}" if key else str(k), unknown_key(k, allowed))
    for k in sorted(required):
        if k not in d:
            raise SpecError(source, f"{key}.{k}" if key else k, "is required")
    return d
