"""Real hands from URDF (and MJCF) files: Pinocchio builds the model, handsearch reads it.

:func:`import_hand` turns a robot description into a :class:`~handsearch.model.spec.HandSpec`:

* Pinocchio (``pinocchio.buildModelFromUrdf``, ``buildModelFromMJCF`` for ``.xml``) builds
  the kinematic tree; fixed joints are collapsed into frames by Pinocchio itself.
* The chosen ``palm`` link is the hand file's palm frame.  Every chosen ``tip`` frame (a
  link or any other frame) becomes a fingertip contact of the chosen type, at the frame's
  origin moved by ``tip_offset`` (in the tip frame, file units); its finger is the chain of
  joints on the path from the palm down to the tip.  Two tips may not share a joint.
* Joint axes and points are read in the palm frame at one configuration ``q``: the values
  given (``{URDF joint name: value}``, radians or file lengths) and, for every other joint,
  the **generic default pose** :func:`default_value` (the neutral pose of most hands is
  singular: straight fingers, parallel axes).
* Revolute and continuous joints (Pinocchio ``RX/RY/RZ``, ``RevoluteUnaligned`` and their
  unbounded versions) become ``R``, prismatic ones (``PX/PY/PZ``, ``PrismaticUnaligned``)
  ``P``, spherical ones ``S``; any other joint type on a finger is an error naming it.
* Joint limits are kept as ``limits``: the travel from the imported pose
  (``[lower − q, upper − q]``).
* URDF ``mimic`` joints become ``linkage`` couplings (one actuator drives the leader and its
  followers, ``q_f = multiplier·q_leader + offset``; chains of mimics are followed to their
  root), and so do MJCF's linear joint equality constraints (``polycoef="c0 c1 0 0 0"``).  A
  mimic naming no joint, a cyclic mimic, a nonlinear equality, or ``--q`` given to a
  follower is an error.
* A file :mod:`handsearch.model.urdf_export` wrote carries a ``<handsearch>`` element (MJCF:
  ``<custom><text name="handsearch.*">``): its contact types and normals, actuated joints,
  object point and reference pose (``q = 0``) are read back (:func:`_handsearch`).
* Lengths are converted to millimetres (URDF and MJCF lengths are metres) and rounded to
  1e-6 mm; names that the hand-file rule rejects (``joint_0.0``) are sanitised
  deterministically (:func:`sanitize`), the original kept as ``source_name``.

Every problem is a :class:`~handsearch.errors.SpecError` naming the file and the option or
joint (one line on the command line, exit code 2).

Examples
--------
>>> import tempfile, os
>>> urdf = '''<robot name="demo"><link name="palm"/><link name="l1"/><link name="l2"/>
... <joint name="j.1" type="revolute"><parent link="palm"/><child link="l1"/>
...   <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
... <joint name="j.2" type="revolute"><parent link="l1"/><child link="l2"/>
...   <origin xyz="0 0 0.04"/><axis xyz="0 1 0"/><mimic joint="j.1" multiplier="2"/>
...   <limit lower="-2" upper="2" effort="1" velocity="1"/></joint></robot>'''
>>> path = os.path.join(tempfile.mkdtemp(), "demo.urdf")
>>> _ = open(path, "w").write(urdf)
>>> hand = import_hand(path, "palm", ["l2"], tip_offsets=[(0, 0, 0.03)])
>>> [j.name for j in hand.joints], [j.source_name for j in hand.joints]
(['j_1', 'j_2'], ['j.1', 'j.2'])
>>> hand.couplings[0].joints, hand.couplings[0].ratios, hand.actuated
(('j_1', 'j_2'), (Fraction(1, 1), Fraction(2, 1)), ('mimic_j_1',))
>>> import_hand(path, "palm", ["nowhere"])
Traceback (most recent call last):
...
handsearch.errors.SpecError: ...demo.urdf: --tip: no link or frame 'nowhere' (frames: universe, palm, j.1, l1, j.2, l2)
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import re
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from handsearch.core.tolerances import GEOM_TOL
from handsearch.errors import SpecError
from handsearch.model.handfile import RESERVED, dump_hand, loads
from handsearch.model.spec import (
    Contact,
    ContactType,
    Coupling,
    CouplingType,
    Finger,
    HandSpec,
    Joint,
    JointType,
)

__all__ = [
    "GOLDEN",
    "LENGTH_TO_MM",
    "Imported",
    "default_value",
    "import_hand",
    "import_text",
    "resolve",
    "sanitize",
]

log = logging.getLogger(__name__)

LENGTH_TO_MM = 1000.0  #: URDF and MJCF lengths are metres; hand files are written in mm
GOLDEN = (math.sqrt(5) - 1) / 2  #: step of the default pose's low-discrepancy fractions
_DIGITS = 6  #: decimals kept of lengths in mm (1e-6 mm)
_AXIS_DIGITS = 12  #: decimals kept of unit-axis components

_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
_CONTINUOUS = {"JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned"}
_PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}
_SPHERICAL = {"JointModelSpherical"}


@dataclass(frozen=True, slots=True)
class Imported:
    """A hand imported from a robot description, with what it was read at.

    ``hand`` is the spec as its hand file reads back (:func:`import_text` text, loaded);
    ``q`` maps every finger joint's source name to the value it was read at (radians or
    file lengths); ``text`` is the hand file.
    """

    hand: HandSpec
    q: dict
    text: str


def sanitize(name: str, taken: set[str]) -> str:
    """A hand-file name for ``name``, not in ``taken`` (which it is added to).

    Every character outside ``[A-Za-z0-9_]`` becomes ``_``; a leading digit gets the prefix
    ``j_``; a reserved name (``x y z O I D``) gets a trailing ``_``; a name already taken gets
    ``_2``, ``_3``, ... (first come, first served, so the result depends only on the order).

    >>> t = set()
    >>> sanitize("joint_0.0", t), sanitize("joint_0-0", t), sanitize("3rd", t), sanitize("x", t)
    ('joint_0_0', 'joint_0_0_2', 'j_3rd', 'x_')
    """
    s = re.sub(r"[^A-Za-z0-9_]", "_", name) or "_"
    if s[0].isdigit():
        s = "j_" + s
    if s in RESERVED:
        s += "_"
    out, k = s, 2
    while out in taken:
        out, k = f"{s}_{k}", k + 1
    taken.add(out)
    return out


def default_value(k: int, lower: float, upper: float) -> float:
    """The default (generic) value of the model's joint number ``k`` (1-based).

    ``lower + φ_k·(upper − lower)`` with ``φ_k = 0.25 + 0.5·frac(k·0.618…)`` (a golden-ratio
    sequence: inside the middle half of the range, and different from joint to joint so that
    no two fingers sit in the same pose).  A joint without finite limits takes ``φ_k − 0.5``
    (radians or file lengths, within ±0.25).

    >>> round(default_value(1, -1.0, 1.0), 6), round(default_value(2, 0.0, 1.6), 6)
    (0.118034, 0.588854)
    """
    phi = 0.25 + 0.5 * ((k * GOLDEN) % 1.0)
    if math.isfinite(lower) and math.isfinite(upper) and upper > lower:
        return lower + phi * (upper - lower)
    return phi - 0.5


# ------------------------------------------------------------------------- reading
def _err(path, key: str, rule: str) -> SpecError:
    return SpecError(str(path), key, rule)


def resolve(path) -> Path:
    """The file ``path`` names: a path, or ``DIST:SUFFIX``, a file shipped by an installed package.

    ``example-robot-data:allegro_hand_description/urdf/allegro_right_hand.urdf`` is the
    file of the distribution ``example-robot-data`` whose path ends with the suffix (so
    commands reproducing a library hand work wherever the package is installed).
    """
    p = Path(path)
    text = str(path)
    if p.exists() or ":" not in text:
        return p
    from importlib import metadata

    dist, _, suffix = text.partition(":")
    try:
        files = metadata.files(dist) or []
    except metadata.PackageNotFoundError:
        raise _err(text, "", f"package '{dist}' is not installed (pip install 'handsearch[hands]')") from None
    hits = sorted(str(f) for f in files if str(f).replace("\\", "/").endswith("/" + suffix.lstrip("/")))
    if not hits:
        raise _err(text, "", f"package '{dist}' ships no file ending in '{suffix}'")
    return Path(metadata.distribution(dist).locate_file(hits[0]))


def _build(path: Path, src: str):
    import pinocchio as pin

    if not path.is_file():
        raise _err(src, "", "file not found")
    build = pin.buildModelFromMJCF if path.suffix.lower() == ".xml" else pin.buildModelFromUrdf
    with _captured_stderr() as said:  # urdfdom prints its reasons on file descriptor 2
        try:
            model, exc = build(str(path)), None
        except (ValueError, RuntimeError, OSError) as e:  # Pinocchio: long multi-line texts
            model, exc = None, e
    reason = " ".join(line.strip() for line in said if line.strip() and not line.strip().startswith("at line"))
    if exc is not None:
        msg = " ".join(f"{reason} {exc}".split())[:400]
        kind = "MJCF" if path.suffix.lower() == ".xml" else "URDF"
        raise _err(src, "", f"is not a {kind} file Pinocchio can read: {msg}")
    if reason:
        log.warning("%s: %s", src, reason)
    return model


@contextlib.contextmanager
def _captured_stderr():
    """Collect what C++ code writes on file descriptor 2 (a list of lines once done).

    The descriptor is process-wide: for the duration of a model build, whatever any thread
    writes there is collected too (and logged as a warning when the build succeeds).
    """
    lines: list[str] = []
    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:  # no descriptor 2 to capture
        yield lines
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines.extend(tmp.read().decode("utf-8", "replace").splitlines())


def _mimics(path: Path, src: str) -> dict[str, tuple[str, float, float]]:
    """``{follower: (leader, multiplier, offset)}`` from a URDF's ``<mimic>`` tags (or MJCF's
    linear ``<equality><joint>`` constraints)."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise _err(src, "", f"is not valid XML: {exc}") from None
    if path.suffix.lower() == ".xml":
        return _mjcf_couplings(root, src)
    joints = {j.get("name"): j for j in root.iter("joint")}
    out = {}
    for name, j in joints.items():
        m = j.find("mimic")
        if m is None:
            continue
        leader = m.get("joint")
        if leader not in joints:
            raise _err(src, f"joints.{name}.mimic", f"names joint '{leader}', which does not exist")
        if joints[leader].get("type") == "fixed":
            raise _err(src, f"joints.{name}.mimic", f"names the fixed joint '{leader}'")
        try:
            out[name] = (leader, float(m.get("multiplier", 1)), float(m.get("offset", 0)))
        except ValueError:
            raise _err(src, f"joints.{name}.mimic", "multiplier and offset must be numbers") from None
    return out


def _mjcf_couplings(root, src: str) -> dict[str, tuple[str, float, float]]:
    """MJCF ``<equality><joint joint1=F joint2=L polycoef="c0 c1 0 0 0"/>``: ``q_F = c1·q_L + c0``."""
    names = {j.get("name") for j in root.iter("joint")}
    out = {}
    for eq in root.iter("equality"):
        for e in eq.iter("joint"):
            f, lead = e.get("joint1"), e.get("joint2")
            key = f"equality.joint.{f}"
            if e.get("active", "true") == "false":
                continue
            if f not in names:
                raise _err(src, key, f"joint1 names joint '{f}', which does not exist")
            if lead is None:
                raise _err(src, key, "holds the joint at a constant (no joint2), which is not imported")
            if lead not in names:
                raise _err(src, key, f"joint2 names joint '{lead}', which does not exist")
            try:
                c = [float(x) for x in e.get("polycoef", "0 1 0 0 0").split()] + [0.0] * 5
            except ValueError:
                raise _err(src, key, "polycoef must be numbers") from None
            if any(c[2:5]):
                raise _err(src, key, f"is a nonlinear coupling (polycoef {' '.join(map(str, c[:5]))}); "
                                     "only linear ones are imported")
            out[f] = (lead, c[1], c[0])
    return out


def _root(path, mimics, name: str) -> tuple[str, float, float]:
    """The joint a mimic chain ends at, and ``q_name = ratio·q_root + offset``."""
    ratio, offset, seen, j = 1.0, 0.0, [name], name
    while j in mimics:
        leader, m, o = mimics[j]
        ratio, offset = ratio * m, offset + ratio * o  # q_j = m·q_leader + o
        if leader in seen:
            raise _err(path, f"joints.{name}.mimic", "is cyclic: " + " -> ".join(seen + [leader]))
        seen.append(leader)
        j = leader
    return j, ratio, offset


def _frame_id(model, path, key: str, name: str) -> int:
    if not model.existFrame(name):
        names = [f.name for f in model.frames]
        shown = ", ".join(names[:12]) + (f", ... ({len(names)} frames)" if len(names) > 12 else "")
        raise _err(path, key, f"no link or frame '{name}' (frames: {shown})")
    return model.getFrameId(name)


def _chain(model, path, palm: int, tip: int, tip_name: str, palm_name: str) -> list[int]:
    """Joint ids on the path palm → tip (frame-tree walk; fixed joints are frames)."""
    out, f = [], tip
    while f != palm:
        fr = model.frames[f]
        if f == 0 or fr.parentFrame == f:
            raise _err(path, "--tip", f"'{tip_name}' is not a descendant of the palm '{palm_name}'")
        if fr.type.name == "JOINT":
            out.append(fr.parentJoint)
        f = fr.parentFrame
    return out[::-1]


def _set(q: np.ndarray, jm, value: float) -> None:
    if jm.nq == 1:
        q[jm.idx_q] = value
    elif jm.nq == 2:  # unbounded revolute: (cos, sin)
        q[jm.idx_q : jm.idx_q + 2] = (math.cos(value), math.sin(value))


def _round_mm(v) -> tuple[float, float, float]:
    return tuple(round(float(x) * LENGTH_TO_MM, _DIGITS) + 0.0 for x in v)  # type: ignore[return-value]


def _round_axis(v) -> tuple[float, float, float]:
    a = np.asarray(v, float)
    a = a / np.linalg.norm(a)
    return tuple(round(float(x), _AXIS_DIGITS) + 0.0 for x in a)  # type: ignore[return-value]


def import_hand(path: str | Path, palm: str, tips: Sequence[str], **options) -> HandSpec:
    """The hand of a URDF (or MJCF ``.xml``) file as its hand file reads back.

    ``import_text(path, palm, tips, **options).hand``: see :func:`import_text`.
    """
    return import_text(path, palm, tips, **options).hand


def import_text(
    path: str | Path,
    palm: str,
    tips: Sequence[str],
    q: Mapping[str, float] | None = None,
    tip_offsets: Sequence[Sequence[float]] | None = None,
    contact: str | ContactType = "point",
    name: str | None = None,
    command: str = "",
) -> Imported:
    """Import a hand and write its hand file.

    Parameters
    ----------
    path : str or Path
        A file, or ``DIST:SUFFIX`` (see :func:`resolve`).
    palm : str
        Link (frame) taken as the palm; its frame is the hand file's palm frame.
    tips : list of str
        One frame per finger; the fingertip contact sits at its origin (plus offset).
    q : dict, optional
        ``{joint name: value}`` overriding the default pose (radians, file lengths).
    tip_offsets : list of 3-vectors, optional
        One offset for every tip, or one per tip (tip frame, file lengths).
    contact : {"point", "soft", "rigid", "sliding"}
        Contact type of every tip.  ``soft`` and ``sliding`` need a normal: it points from
        the contact to the object point O (the contacts' centroid), or along the tip
        frame's z axis where they coincide.  A tip the file's ``<handsearch>`` element
        describes (:func:`_handsearch`: files :mod:`handsearch.model.urdf_export` writes) keeps
        the type and normal written there unless ``contact`` is another type than point; the
        element also gives the actuated joints, the object point and the pose (``q = 0``).
    name : str, optional
        Hand name (default: the robot's name).
    command : str, optional
        The command line written into the file's header.
    """
    import pinocchio as pin

    src = str(path)
    path = resolve(path)
    model = _build(path, src)
    mimics = _mimics(path, src)
    ctype, tips, offsets = _options(src, contact, tips, tip_offsets)
    meta = _handsearch(path)
    kinds = {t: _meta_contact(src, meta, t) for t in tips} if ctype is ContactType.POINT else {}
    palm_id = _frame_id(model, src, "--palm", palm)
    chains = _chains(model, src, palm_id, palm, tips)
    values, limits = _pose(model, src, mimics, q or {}, zero=meta.get("pose") == "reference")
    qv = pin.neutral(model)
    for jid, v in values.items():
        _set(qv, model.joints[jid], v)
    data = model.createData()
    pin.forwardKinematics(model, data, qv)
    pin.updateFramePlacements(model, data)
    pin.computeJointJacobians(model, data, qv)
    oMp = data.oMf[palm_id]

    # names: contacts C1.., fingers after their tips, joints after the URDF joints
    taken = set(RESERVED) | {f"C{i + 1}" for i in range(len(tips))}
    finger_names = [sanitize(t, taken) for t in tips]
    joint_names = {jid: sanitize(model.names[jid], taken) for c in chains for jid in c}

    fingers, contact_pts, tip_z = [], [], []
    for fi, (t, chain) in enumerate(zip(tips, chains)):
        joints = tuple(_joint(model, data, oMp, jid, joint_names[jid], values.get(jid, 0.0), limits(jid), src)
                       for jid in chain)
        oMt = data.oMf[_frame_id(model, src, "--tip", t)]
        c = oMp.actInv(oMt).act(np.asarray(offsets[fi], float))
        contact_pts.append(c)
        tip_z.append(oMp.rotation.T @ oMt.rotation[:, 2])
        ct, n = kinds.get(t) or (ctype, None)
        normal = None if n is None else _round_axis(oMp.rotation.T @ oMt.rotation @ n)  # n: in the tip frame
        fingers.append(Finger(finger_names[fi], joints, Contact(f"C{fi + 1}", ct, _round_mm(c), normal, t)))
    O = np.mean(contact_pts, axis=0)
    for i, (c, z) in enumerate(zip(contact_pts, tip_z)):
        ci = fingers[i].contact
        if ci.normal is None and ci.type in (ContactType.SOFT, ContactType.SLIDING):
            n = O - c if np.linalg.norm(O - c) > GEOM_TOL * max(1.0, float(np.linalg.norm(c))) else z
            fingers[i] = replace(fingers[i], contact=replace(ci, normal=_round_axis(n)))
    if "reference" in meta:  # the object point O, in the file's palm link
        ref = _meta_vector(src, meta, "reference")
        O = oMp.actInv(data.oMf[model.getFrameId("palm")] if model.existFrame("palm") else oMp).act(ref)

    unit = {model.names[j]: LENGTH_TO_MM if model.joints[j].shortname() in _PRISMATIC else 1.0
            for j in range(1, model.njoints)}
    couplings = _mimic_couplings(src, mimics, [(model.names[j], joint_names[j]) for c in chains for j in c], taken,
                                 unit)
    spec = HandSpec(name or model.name or path.stem, tuple(fingers), (), _round_mm(O), "mm", src, couplings)
    at = {model.names[j]: values[j] for c in chains for j in c if j in values}  # S joints: neutral
    head = [f"imported from {src} by handsearch import-urdf"]
    if command:
        head.append(f"command: {command}")
    head.append("pose (source joint names; radians, file lengths):")
    head += [f"  {k} = {v:.9g}" for k, v in at.items()]
    actuated = spec.actuable if "actuated" not in meta else _meta_actuated(meta, model, chains, joint_names, couplings)
    text = dump_hand(replace(spec, actuated=actuated), header="\n".join(head))
    return Imported(loads(text, src), at, text)


def _options(src: str, contact, tips, tip_offsets):
    """Contact type, tips and one offset per tip, checked."""
    try:
        ctype = ContactType(contact) if not isinstance(contact, ContactType) else contact
    except ValueError:
        raise _err(src, "--contact", f"must be one of point, soft, rigid, sliding, got '{contact}'") from None
    tips = list(tips)
    if not tips:
        raise _err(src, "--tip", "at least one tip frame is required")
    if len(set(tips)) != len(tips):
        raise _err(src, "--tip", f"each tip must be named once, got {', '.join(tips)}")
    offsets = [(0.0, 0.0, 0.0)] if not tip_offsets else [tuple(map(float, o)) for o in tip_offsets]
    if len(offsets) == 1:
        offsets = offsets * len(tips)
    if len(offsets) != len(tips) or any(len(o) != 3 for o in offsets):
        raise _err(src, "--tip-offset", f"give one X,Y,Z offset for all tips or one per tip ({len(tips)}), "
                   f"got {len(offsets)}")
    return ctype, tips, offsets


def _handsearch(path: Path) -> dict[str, str]:
    """The ``<handsearch>`` element of a file :mod:`handsearch.model.urdf_export` wrote (MJCF:
    ``<custom><text name="handsearch.KEY" data="..."/>``) as ``{key: text}``; ``{}`` if none.

    Keys: ``pose`` (``reference``: joints not given by ``q`` take 0, not the generic default),
    ``reference`` (the object point O in the link ``palm``, metres), ``actuated`` (joint names),
    ``contact.FRAME`` (``TYPE [nx ny nz]``: that tip's contact type and normal, tip frame).
    """
    root = ET.parse(path).getroot()  # parsed (and checked) by _mimics already
    if path.suffix.lower() == ".xml":
        return {t.get("name", "")[11:]: t.get("data", "") for t in root.iter("text")
                if t.get("name", "").startswith("handsearch.")}
    el = root.find("handsearch")
    if el is None:
        return {}
    out = dict(el.attrib)
    for c in el.iter("contact"):
        out[f"contact.{c.get('frame')}"] = f"{c.get('type', 'point')} {c.get('normal', '')}".strip()
    return out


def _meta_vector(src: str, meta: dict, key: str, words=None) -> np.ndarray:
    words = meta[key].split() if words is None else words
    try:
        v = np.array([float(w) for w in words])
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise ValueError
    except ValueError:
        raise _err(src, f"handsearch.{key}", f"must be three numbers, got '{meta[key]}'") from None
    return v


def _meta_contact(src: str, meta: dict, tip: str):
    """``(type, normal or None)`` of a tip the file's ``<handsearch>`` element describes, else None."""
    key = f"contact.{tip}"
    if key not in meta:
        return None
    words = meta[key].split() or ["point"]
    try:
        ct = ContactType(words[0])
    except ValueError:
        raise _err(src, f"handsearch.{key}", f"must be one of point, soft, rigid, sliding, got '{words[0]}'") from None
    n = _meta_vector(src, meta, key, words[1:]) if len(words) > 1 else None
    if ct in (ContactType.SOFT, ContactType.SLIDING) and n is None:
        raise _err(src, f"handsearch.{key}", f"a {ct.value} contact needs a normal ('{ct.value} nx ny nz')")
    return ct, n


def _meta_actuated(meta: dict, model, chains, joint_names, couplings) -> tuple[str, ...]:
    """The hand's actuators from the ``<handsearch>`` element's joint names (a coupled joint:
    its coupling; joints on no imported finger are left out)."""
    hand_name = {model.names[j]: joint_names[j] for c in chains for j in c}
    lead = {j: k.name for k in couplings for j in k.joints}
    out: list[str] = []
    for a in meta["actuated"].split():
        if a in hand_name and lead.get(hand_name[a], hand_name[a]) not in out:
            out.append(lead.get(hand_name[a], hand_name[a]))
    return tuple(out)


def _chains(model, src: str, palm_id: int, palm: str, tips) -> list[list[int]]:
    """The joints of every finger, palm to tip; no joint on two fingers."""
    chains: list[list[int]] = []
    owner: dict[int, str] = {}
    for t in tips:
        chain = _chain(model, src, palm_id, _frame_id(model, src, "--tip", t), t, palm)
        for jid in chain:
            if jid in owner:
                raise _err(src, "--tip", f"joint '{model.names[jid]}' lies on the paths to both '{owner[jid]}' and "
                           f"'{t}': fingers must be separate chains (choose a palm below it)")
            owner[jid] = t
        chains.append(chain)
    return chains


def _pose(model, src: str, mimics, q: Mapping[str, float], zero: bool = False):
    """Every 1-DOF joint's value (given, mimicking, or :func:`default_value`; 0 with ``zero``)
    and its limits."""
    by_name = {model.names[j]: j for j in range(1, model.njoints)}
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit

    def limits(jid: int) -> tuple[float, float]:
        jm = model.joints[jid]
        if jm.nq != 1:  # unbounded revolutes (cos, sin) and multi-DOF joints
            return -math.inf, math.inf
        return float(lo[jm.idx_q]), float(hi[jm.idx_q])

    given: dict[str, float] = {}
    for k, v in q.items():
        if k not in by_name:
            raise _err(src, "--q", f"unknown joint '{k}'")
        if k in mimics:
            raise _err(src, "--q", f"joint '{k}' mimics '{_root(src, mimics, k)[0]}': give that joint's value instead")
        a, b = limits(by_name[k])
        if not a - 1e-12 <= float(v) <= b + 1e-12:
            raise _err(src, "--q", f"{k}={float(v):g} is outside the joint limits [{a:g}, {b:g}]")
        given[k] = float(v)

    def value(jid: int) -> float:
        nm = model.names[jid]
        if nm in mimics:
            root, ratio, off = _root(src, mimics, nm)
            if root not in by_name:
                raise _err(src, f"joints.{nm}.mimic", f"names joint '{root}', which Pinocchio's model does not have")
            return ratio * value(by_name[root]) + off
        if nm in given:
            return given[nm]
        return 0.0 if zero else default_value(jid, *limits(jid))

    one_dof = [j for j in range(1, model.njoints) if model.joints[j].nv == 1]
    return {j: value(j) for j in one_dof}, limits


def _joint(model, data, oMp, jid: int, name: str, value: float, limits, src: str) -> Joint:
    """The hand-file joint of Pinocchio joint ``jid``, in the palm frame at the pose."""
    import pinocchio as pin

    jm = model.joints[jid]
    short, nm = jm.shortname(), model.names[jid]
    oMi = data.oMi[jid]
    point = _round_mm(oMp.actInv(oMi).translation)
    if short in _SPHERICAL:
        return Joint(name, JointType.S, (), point, source_name=nm)
    if short not in _REVOLUTE | _CONTINUOUS | _PRISMATIC:
        raise _err(src, f"joints.{nm}", f"is a Pinocchio {short} joint, which has no hand-file equivalent "
                   "(R, P and S are imported)")
    J = np.asarray(pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.LOCAL)).reshape(6, model.nv)
    v, w = J[:3, jm.idx_v], J[3:, jm.idx_v]  # the joint's twist in its own frame
    slide = short in _PRISMATIC
    axis = _round_axis(oMp.rotation.T @ oMi.rotation @ (v if slide else w))
    a, b = limits
    lim = None
    if math.isfinite(a) and math.isfinite(b):
        scale = LENGTH_TO_MM if slide else 1.0
        lim = (round((a - value) * scale, 9) + 0.0, round((b - value) * scale, 9) + 0.0)
        if not lim[0] <= 0 <= lim[1]:  # a mimic follower pushed out of its own range
            log.warning("%s: joint %s sits outside its limits at the imported pose", src, nm)
            lim = None
    return Joint(name, JointType.P if slide else JointType.R, (axis,), point, limits=lim, source_name=nm)


def _mimic_couplings(src: str, mimics, joints, taken: set[str], unit=None) -> tuple[Coupling, ...]:
    """One linkage per mimic root driving two or more of the hand's ``(source, hand)`` joints.

    ``unit``: hand units per file unit of each source joint (mm per metre for a prismatic
    joint), so that a prismatic joint mimicking a revolute one gets its ratio in mm/rad.
    """
    unit = unit or {}
    groups: dict[str, list[tuple[str, float]]] = {}
    for nm, hn in joints:
        root, ratio, _ = _root(src, mimics, nm) if nm in mimics else (nm, 1.0, 0.0)
        groups.setdefault(root, []).append((hn, ratio * unit.get(nm, 1.0) / unit.get(root, 1.0)))
    return tuple(
        Coupling(sanitize("mimic_" + root, taken), tuple(m[0] for m in ms), tuple(m[1] for m in ms),
                 CouplingType.LINKAGE)
        for root, ms in groups.items()
        if len(ms) >= 2
    )
