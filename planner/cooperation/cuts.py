"""Cuts of G_v at a delegation point p_d: do the parts beyond it need a team of their own?

Simple cut: remove p_d; each connected component left is a part that a drone or a team can
clear independently while p_d is held. Complex cut: remove p_d and every node it sees; if G_v
still falls apart a guard must stay at p_d; if not, the guard still stays and the division
recurses on the remaining component (at its node seeing the most of it)."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import networkx as nx
import shapely

from planner.composed.structures import FloorStructures


class CutKind(enum.Enum):
    SIMPLE = "simple"  # removing p_d splits G_v
    COMPLEX = "complex"  # removing p_d and what it sees splits G_v
    NONE = "none"  # neither splits: p_d is held and the rest stays one part


@dataclass(frozen=True)
class Cut:
    kind: CutKind
    at: int  # the G_v node cut at
    removed: frozenset[int]
    parts: tuple[frozenset[int], ...]  # largest first


def simple_cut(gv: nx.Graph, node: int) -> tuple[frozenset[int], ...]:
    h = gv.copy()
    h.remove_node(node)
    return _parts(h)


def seen_nodes(fs: FloorStructures, node: int) -> frozenset[int]:
    """G_v nodes visible from `node` (itself excluded)."""
    view = fs.views[node].buffer(1e-9)
    shapely.prepare(view)
    return frozenset(n for n in fs.gv.nodes if n != node and view.covers(shapely.Point(fs.xy(n))))


def complex_cut(fs: FloorStructures, node: int) -> tuple[frozenset[int], ...]:
    removed = seen_nodes(fs, node) | {node}
    h = fs.gv.subgraph(n for n in fs.gv.nodes if n not in removed)
    return _parts(h)


def cut_at(fs: FloorStructures, node: int) -> Cut:
    """The simple cut when it splits G_v, else the complex cut (see the module doc)."""
    parts = simple_cut(fs.gv, node)
    if len(parts) > 1:
        return Cut(CutKind.SIMPLE, node, frozenset({node}), parts)
    parts = complex_cut(fs, node)
    removed = frozenset(seen_nodes(fs, node) | {node})
    return Cut(CutKind.COMPLEX if len(parts) > 1 else CutKind.NONE, node, removed, parts)


def divide(fs: FloorStructures, node: int, *, max_depth: int = 8) -> tuple[Cut, ...]:
    """Cuts from `node`: when a cut leaves one part, recurse on it from its node that sees the
    most other nodes of the part, until a cut splits or nothing is left."""
    cuts = []
    current = node
    sub = fs
    for _ in range(max_depth):
        cut = cut_at(sub, current)
        cuts.append(cut)
        if cut.kind is not CutKind.NONE or not cut.parts:
            break
        part = cut.parts[0]
        sub = FloorStructures(fs.floor, fs.space, fs.flyable, fs.cps, fs.gv.subgraph(part | {current}).copy())
        sub.gv.remove_node(current)
        if sub.gv.number_of_nodes() < 2:
            break
        current = max(sorted(part), key=lambda n: len(seen_nodes(sub, n)))
    return tuple(cuts)


def _parts(h: nx.Graph) -> tuple[frozenset[int], ...]:
    return tuple(sorted((frozenset(c) for c in nx.connected_components(h)), key=lambda c: (-len(c), min(c))))
