"""The exact-number reader of hand and design-space files (YAML or TOML).

Numbers written exactly (integers, decimals, fractions as strings such as ``"1/3"``) are
kept exact as :class:`fractions.Fraction`; floats stay floats.  Every rule broken raises a
:class:`~handsearch.errors.SpecError` naming the file, the key path and the rule.  The
hand schema (:mod:`handsearch.model.handfile`) and the design-space schema
(:mod:`handsearch.search.space`) are both read through these functions.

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

import math
import tomllib
from decimal import Decimal, InvalidOperation
from fractions import Fraction
from pathlib import Path
from typing import Any

import yaml

from handsearch.errors import SpecError
from handsearch.model.spec import Num, Vec

__all__ = [
    "AXES",
    "DecimalText",
    "check_keys",
    "parse_axis",
    "parse_number",
    "parse_text",
    "parse_vector",
    "read_mapping",
    "show",
]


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
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError(src, "", "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(src, "", f"cannot read file: {exc}") from None
    return parse_text(text, src, toml=p.suffix.lower() == ".toml")


def parse_text(text: str, source: str, toml: bool = False) -> dict[str, Any]:
    if toml:
        try:
            data = tomllib.loads(text, parse_float=Decimal)
        except tomllib.TOMLDecodeError as exc:
            raise SpecError(source, "", f"is not valid TOML: {exc}") from None
    else:
        try:
            data = yaml.load(text, Loader=_ExactLoader)
        except yaml.YAMLError as exc:
            msg = " ".join(str(exc).split())
            raise SpecError(source, "", f"is not valid YAML: {msg}") from None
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
        return Fraction(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise SpecError(source, key, f"must be a finite number, got {v}")
        return v
    if isinstance(v, (str, Decimal)):
        s = str(v).strip()
        try:
            d = Decimal(s) if "/" not in s else None
        except InvalidOperation:
            d = None
        if d is not None:
            if not d.is_finite():
                raise SpecError(source, key, f"must be a finite number, got {s}")
            return Fraction(d)
        try:
            return Fraction(s)
        except (ValueError, ZeroDivisionError):
            raise SpecError(
                source, key, f"must be a number (integer, decimal or fraction 'p/q'), got {show(v)}"
            ) from None
    raise SpecError(source, key, f"must be a number, got {show(v)}")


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
    return vec


def check_keys(
    d: Any, allowed: set[str], source: str, key: str, required: set[str] | frozenset[str] = frozenset()
) -> dict:
    """``d`` itself if it is a mapping with only ``allowed`` keys and every ``required`` one."""
    if not isinstance(d, dict):
        raise SpecError(source, key, f"must be a mapping, got {show(d)}")
    for k in d:
        if k not in allowed:
            raise SpecError(
                source,
                f"{key}.{k}" if key else str(k),
                f"unknown key (expected one of {', '.join(sorted(allowed))})",
            )
    for k in sorted(required):
        if k not in d:
            raise SpecError(source, f"{key}.{k}" if key else k, "is required")
    return d
