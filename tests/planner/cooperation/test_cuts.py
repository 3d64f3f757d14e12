"""Simple and complex cuts of G_v at a delegation point (pinwheel: three arms off a junction)."""

import itertools

import pytest

from planner.composed.structures import floor_structures
from planner.cooperation.cuts import CutKind, cut_at, divide, seen_nodes, simple_cut
from planner.floors import catalogue


@pytest.fixture(scope="module")
def pinwheel():
    return floor_structures(catalogue.pinwheel(), 0.3)


def far_end_nodes(fs):
    """The three arm ends: the critical points farthest from the junction."""
    return sorted(sorted(fs.gv.nodes, key=lambda n: -(fs.xy(n)[0] ** 2 + fs.xy(n)[1] ** 2))[:3])


def separates(fs, cut) -> bool:
    nodes = set(fs.gv.nodes) - cut.removed
    joined = set().union(*cut.parts) if cut.parts else set()
    crossing = any(fs.gv.has_edge(a, b) for p, q in itertools.combinations(cut.parts, 2) for a in p for b in q)
    return joined == nodes and not crossing


def test_simple_cut_at_an_arm_entrance_splits_off_the_arm(pinwheel):
    ends = far_end_nodes(pinwheel)
    entrance = next(
        n
        for n in pinwheel.gv.nodes
        if len(simple_cut(pinwheel.gv, n)) > 1 and any(len(p) < 4 and p & set(ends) for p in simple_cut(pinwheel.gv, n))
    )
    cut = cut_at(pinwheel, entrance)
    assert cut.kind is CutKind.SIMPLE and len(cut.parts) == 2
    assert len(cut.parts[1]) < len(cut.parts[0]) and len(cut.parts[1] & set(ends)) == 1
    assert separates(pinwheel, cut)


def test_complex_cut_at_the_junction_gives_the_three_arms(pinwheel):
    ends = far_end_nodes(pinwheel)
    junction = min(
        pinwheel.gv.nodes,
        key=lambda n: (
            len(set(pinwheel.gv.nodes) - seen_nodes(pinwheel, n) - {n}) if len(simple_cut(pinwheel.gv, n)) == 1 else 99
        ),
    )
    assert len(simple_cut(pinwheel.gv, junction)) == 1, "removing the junction point alone does not split G_v"
    cut = cut_at(pinwheel, junction)
    assert cut.kind is CutKind.COMPLEX and len(cut.parts) == 3
    assert sorted(min(p & set(ends)) for p in cut.parts) == ends, "one arm end in each part"
    assert separates(pinwheel, cut)


def test_division_recurses_when_no_cut_splits(pinwheel):
    ends = far_end_nodes(pinwheel)
    cuts = divide(pinwheel, ends[0])  # an arm end: it sees its whole arm, neither cut splits there
    assert cuts[0].kind is CutKind.NONE and len(cuts) == 2
    assert cuts[1].kind is CutKind.COMPLEX, "recursing on what is left finds the junction"
    assert sorted(min(p) for p in cuts[1].parts) == ends[1:], "the two other arms"
