"""Parse motion expressions in the paper's notation or ASCII into :class:`Product` values.

Accepted forms (braces optional, factors joined by ``·``, ``⋅`` or ``*``)::

    {T(z)}·{R(C3, y)}·{R(C1, c1c2)}        T(z)*R(C3,y)*R(C1,c1c2)

Subgroups: ``I``, ``R(point, axis)``, ``T(axis)``, ``H(point, axis, pitch)``,
``C(point, axis)``, ``T2(normal)``, ``T3`` (or ``T``), ``G(normal)``, ``Y(normal, pitch)``,
``S(point)``, ``X(axis)``, ``D``, and the non-group ``S2(point, axis, axis)``.

* a *point* is a joint or contact name of the hand, ``O`` (the object reference point),
  or coordinates ``(x, y, z)``;
* an *axis* is ``x``, ``y``, ``z`` (optionally signed), a vector ``(a, b, c)``, the line
  through two named points written like ``c1c2`` (case-insensitive), or the name of a
  joint (``A1``) or joint coordinate (``U1.2``) meaning that joint's axis.

Examples
--------
>>> from handsearch.model.handfile import load_hand
>>> hand = load_hand("search_spaces/hands/2F-2RR.yaml")
>>> p = parse("{G(y)}·{R(C1, c1c2)}", hand)
>>> str(p), p.ascii()
('{G(y)}·{R(C1, c1c2)}', 'G(y)*R(C1,c1c2)')
>>> parse("R(C9, y)", hand)
Traceback (most recent call last):
...
handsearch.errors.ExpressionError: motion 'R(C9, y)': unknown point 'C9' (known: A1, A2, B1, B2, C1, C2, O)
"""

from __future__ import annotations

import re
from fractions import Fraction

from handsearch.algebra import subgroups as sg
from handsearch.core import geom
from handsearch.errors import ExpressionError, one_line
from handsearch.model.reader import MAX_MAGNITUDE, MIN_MAGNITUDE
from handsearch.model.spec import HandSpec, JointType

__all__ = ["parse", "parse_factor_list"]

_TOKEN = re.compile(
    r"\s*(?:(?P<num>[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?(?:/\d+)?)"
    r"|(?P<name>-?[A-Za-z_][A-Za-z0-9_]*(?:\.\d+)?)|(?P<op>[(){}\[\],*·⋅∙]))"
)
_MUL = {"*", "·", "⋅", "∙"}
_AXES = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}
# argument kinds: p point, a axis, n number
_SIGNATURES = {
    "I": "", "D": "", "T3": "", "T": "a", "R": "pa", "H": "pan", "C": "pa",
    "T2": "a", "G": "a", "Y": "an", "S": "p", "X": "a", "S2": "paa",
}


class _Parser:
    def __init__(self, text: str, hand: HandSpec | None) -> None:
        self.text = text
        self.hand = hand
        self.points = hand.points() if hand is not None else {}
        self.tokens = self._lex(text)
        self.i = 0

    def fail(self, msg: str):
        raise ExpressionError(f"motion '{one_line(self.text)}': {msg}")

    def _lex(self, text: str) -> list[tuple[str, str]]:
        out, pos = [], 0
        while pos < len(text):
            if text[pos].isspace():
                pos += 1
                continue
            m = _TOKEN.match(text, pos)
            if not m or m.end() == pos:
                self.fail(f"unexpected character {text[pos]!r} at position {pos}")
            kind = m.lastgroup
            out.append((kind, m.group(kind)))
            pos = m.end()
        return out

    def peek(self):
        return self.tokens[self.i] if self.i < len(self.tokens) else (None, None)

    def take(self, value=None):
        tok = self.peek()
        if tok[0] is None:
            self.fail("unexpected end" + (f", expected '{value}'" if value else ""))
        if value is not None and tok[1] != value:
            self.fail(f"expected '{value}', got '{tok[1]}'")
        self.i += 1
        return tok

    # -- grammar ---------------------------------------------------------------------
    def product(self) -> sg.Product:
        factors = [self.factor()]
        while self.peek()[1] in _MUL:
            self.take()
            factors.append(self.factor())
        if self.peek()[0] is not None:
            self.fail(f"unexpected '{self.peek()[1]}' (join factors with '·' or '*')")
        out = tuple(f for f in factors if not (isinstance(f, sg.Subgroup) and f.kind is sg.Kind.I))
        return sg.Product(out)

    def factor(self):
        braced = self.peek()[1] == "{"
        if braced:
            self.take("{")
        kind, name = self.take()
        if kind != "name" or name not in _SIGNATURES:
            self.fail(f"unknown subgroup '{name}' (expected one of {', '.join(_SIGNATURES)})")
        sig = _SIGNATURES[name]
        args: list = []
        if self.peek()[1] == "(":
            self.take("(")
            while True:
                args.append(self.arg_tokens())
                if self.peek()[1] == ",":
                    self.take(",")
                    continue
                self.take(")")
                break
        if len(args) != len(sig):
            want = {"p": "point", "a": "axis", "n": "number"}
            self.fail(
                f"{name} takes {len(sig)} argument(s) ({', '.join(want[c] for c in sig) or 'none'}), got {len(args)}"
            )
        if braced:
            self.take("}")
        vals = [self.resolve(c, a) for c, a in zip(sig, args)]
        return self.build(name, vals)

    def arg_tokens(self) -> list:
        """One argument: a name, a number, or a parenthesised/bracketed triple."""
        tok = self.peek()
        if tok[1] in ("(", "["):
            close = ")" if tok[1] == "(" else "]"
            self.take()
            nums = []
            while True:
                k, v = self.take()
                if k != "num":
                    self.fail(f"expected a number in a coordinate triple, got '{v}'")
                nums.append(v)
                if self.peek()[1] == ",":
                    self.take(",")
                    continue
                self.take(close)
                break
            if len(nums) != 3:
                self.fail(f"a point or vector needs 3 coordinates, got {len(nums)}")
            return ["vec", tuple(_number(n) for n in nums)]
        k, v = self.take()
        if k == "num":
            return ["num", _number(v)]
        if k == "name":
            return ["name", v]
        self.fail(f"unexpected '{v}'")

    def resolve(self, want: str, arg):
        kind, val = arg
        if want == "n":
            if kind != "num":
                self.fail(f"expected a number, got '{val}'")
            return (val, None)
        if want == "p":
            if kind == "vec":
                return (val, None)
            if kind == "name":
                if val in self.points:
                    return (geom.vec(self.points[val]), val)
                known = ", ".join(sorted(self.points)) or "none: no hand given"
                self.fail(f"unknown point '{val}' (known: {known})")
            self.fail(f"expected a point, got {val}")
        # axis
        if kind == "vec":
            if all(c == 0 for c in val):
                self.fail("an axis must be a non-zero vector")
            return (val, None)
        if kind != "name":
            self.fail(f"expected an axis, got {val}")
        sign = -1 if val.startswith("-") else 1
        bare = val.lstrip("-")
        if bare in _AXES:
            return (tuple(Fraction(sign * c) for c in _AXES[bare]), bare)
        joint_axis = self._joint_axis(bare)
        if joint_axis is not None:
            return (joint_axis, bare)
        line = self._line(bare)
        if line is not None:
            return (line, bare)
        self.fail(
            f"unknown axis '{val}' (use x, y, z, a vector, a joint name, or a line through two named points like c1c2)"
        )

    def _joint_axis(self, name: str):
        if self.hand is None:
            return None
        for j in self.hand.joints:
            if j.name == name and j.type in (JointType.R, JointType.P, JointType.H, JointType.C):
                return geom.vec(j.axes[0])
            if j.type is JointType.U and name in j.coordinates:
                return geom.vec(j.axes[j.coordinates.index(name)])
        return None

    def _line(self, token: str):
        low = {k.lower(): k for k in self.points}
        t = token.lower()
        for cut in range(1, len(t)):
            a, b = t[:cut], t[cut:]
            if a in low and b in low:
                pa, pb = geom.vec(self.points[low[a]]), geom.vec(self.points[low[b]])
                d = geom.sub(pb, pa)
                if geom.is_zero_vec(d):
                    self.fail(f"line '{token}': points {low[a]} and {low[b]} coincide")
                return d
        return None

    def build(self, name: str, vals):
        try:
            if name == "I":
                return sg.I()
            if name == "D":
                return sg.D()
            if name == "T3":
                return sg.T3()
            if name == "T":
                return sg.T(vals[0][0], axis_label=vals[0][1])
            if name in ("T2", "G", "X"):
                return getattr(sg, name)(vals[0][0], axis_label=vals[0][1])
            if name == "Y":
                return sg.Y(vals[0][0], vals[1][0], axis_label=vals[0][1])
            if name == "S":
                return sg.S(vals[0][0], point_label=vals[0][1])
            if name in ("R", "C"):
                return getattr(sg, name)(vals[0][0], vals[1][0], point_label=vals[0][1], axis_label=vals[1][1])
            if name == "H":
                return sg.H(vals[0][0], vals[1][0], vals[2][0], point_label=vals[0][1], axis_label=vals[1][1])
            if name == "S2":
                p, lab = vals[0]
                a = sg.R(p, vals[1][0], point_label=lab, axis_label=vals[1][1])
                b = sg.R(p, vals[2][0], point_label=lab, axis_label=vals[2][1])
                return sg.S2(a, b)
        except ValueError as exc:
            self.fail(str(exc))
        raise AssertionError(name)


#: numbers in an expression obey the hand files' bounds (:data:`handsearch.model.reader.MAX_MAGNITUDE`)
_MAX_MAGNITUDE = MAX_MAGNITUDE
_MIN_MAGNITUDE = MIN_MAGNITUDE


def _number(text: str):
    exp = text.lower().partition("e")[2]
    if exp and abs(int(exp.split("/")[0] or 0)) > 40:  # do not build 10**999999
        raise ExpressionError(
            f"number '{text}' must be 0 or between {_MIN_MAGNITUDE:g} and {_MAX_MAGNITUDE:g} in magnitude")
    try:
        q = Fraction(text)
    except (ValueError, ZeroDivisionError):
        raise ExpressionError(f"not a number: '{text}'") from None
    if q != 0 and not _MIN_MAGNITUDE <= abs(q) <= _MAX_MAGNITUDE:
        raise ExpressionError(
            f"number '{text}' must be 0 or between {_MIN_MAGNITUDE:g} and {_MAX_MAGNITUDE:g} in magnitude")
    return q


def parse(text: str, hand: HandSpec | None = None) -> sg.Product:
    """Parse a motion expression; point and line names resolve against ``hand``."""
    if not isinstance(text, str) or not text.strip():
        raise ExpressionError("motion expression is empty")
    t = text.strip()
    if t.startswith("{T}"):  # Hervé writes {T} for all translations
        t = "{T3}" + t[3:]
    t = re.sub(r"(?<![A-Za-z0-9_])T(?=\s*(?:$|[*·⋅∙}]))", "T3", t)
    p = _Parser(t, hand)
    p.text = text
    return p.product()


def parse_factor_list(texts, hand: HandSpec | None = None) -> list[sg.Product]:
    """Parse several expressions (e.g. a space file's primitives)."""
    return [parse(t, hand) for t in texts]
