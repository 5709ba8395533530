"""The graph of kinematic constraints: palm, links and object, the pairs as labelled edges."""

from __future__ import annotations

import networkx as nx

from handsearch.algebra.subgroups import Subgroup
from handsearch.analysis._reduce.factors import _text, finger_factors
from handsearch.model.spec import Contact, ContactType, Finger, HandSpec, JointType


def _edge_labels(finger: Finger) -> list[tuple[str, str]]:
    """(pair name, subgroup text) per edge of a finger, palm to object (U as {S2})."""
    out = []
    for j in finger.joints:
        fs = _joint_factors(finger, j)
        out.append((j.name, f"{{S2({j.name})}} = {_text(fs)}" if j.type is JointType.U else _text(fs)))
    c = finger.contact
    out.append((c.name, _text(finger_factors(Finger(finger.name, (), c)))))
    return out


def _joint_factors(finger: Finger, joint, locked=()) -> list[Subgroup]:
    """The subgroups of one joint of a finger (its contact left out)."""
    rigid = Contact(finger.contact.name, ContactType.RIGID, finger.contact.point)
    return finger_factors(Finger(finger.name, (joint,), rigid), locked)


def _with_s2(finger: Finger, locked=()) -> str | None:
    """The finger's product with each free universal joint written ``{S2(NAME)}`` (or None)."""
    parts, any_u = [], False
    for j in finger.joints:
        fs = _joint_factors(finger, j, locked)
        if j.type is JointType.U and len(fs) == 2:
            parts.append(f"{{S2({j.name})}}")
            any_u = True
        else:
            parts += [str(x) for x in fs]
    if not any_u:
        return None
    parts += [str(x) for x in finger_factors(Finger(finger.name, (), finger.contact))]
    return "·".join(parts)


def constraint_graph(hand: HandSpec) -> nx.MultiGraph:
    """The graph of kinematic constraints: palm, links and object; pairs as edges.

    Node attributes: ``kind`` (palm, link, object), ``finger``, ``index`` (number as in
    the paper's figures: 1 is the palm, the object comes after the first finger's links).
    Edge attributes: ``pair`` (joint or contact name), ``label`` (its subgroup), ``finger``.
    """
    g = nx.MultiGraph(name=hand.name)
    g.add_node("palm", kind="palm", finger=None)
    g.add_node("object", kind="object", finger=None)
    for f in hand.fingers:
        labels = _edge_labels(f)
        prev = "palm"
        for k, (pair, lab) in enumerate(labels):
            node = "object" if k == len(labels) - 1 else f"{f.name}.{k + 1}"
            if node != "object":
                g.add_node(node, kind="link", finger=f.name)
            g.add_edge(prev, node, pair=pair, label=lab, finger=f.name)
            prev = node
    # paper-style numbering: palm 1, first finger's links, object, then the others
    order = ["palm"]
    for i, f in enumerate(hand.fingers):
        order += [n for n in g.nodes if g.nodes[n]["finger"] == f.name]
        if i == 0:
            order.append("object")
    if "object" not in order:
        order.append("object")
    for i, n in enumerate(order, 1):
        g.nodes[n]["index"] = i
    return g
