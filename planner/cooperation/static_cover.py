"""Greedy static-guard cover: drones parked at critical points that together see the whole
free space clear it at t = 0, so the cover size bounds the drones any floor needs."""

from __future__ import annotations

import heapq

import shapely

from planner.composed.structures import FloorStructures
from planner.search.critical_points import MIN_UNSEEN_M2, Check


def static_cover(fs: FloorStructures, *, check: Check = None) -> tuple[int, ...]:
    """G_v nodes whose visibility polygons cover the free space, chosen greedily (largest
    unseen area first). NoPlanError cannot occur here: `floor_structures` checked coverage.
    `check()` is called at each step (it may raise to stop the work)."""
    polys = {}
    for n in sorted(fs.gv.nodes):
        if check is not None:
            check()
        polys[n] = fs.view(n)
    unseen = fs.space.free
    chosen: list[int] = []
    # Lazy greedy: a node's gain only shrinks as the cover grows, so a stale gain bounds it.
    heap = [(-p.area, n) for n, p in sorted(polys.items())]
    heapq.heapify(heap)
    while heap and unseen.area > MIN_UNSEEN_M2:
        if check is not None:
            check()
        _, best = heapq.heappop(heap)
        gain = unseen.intersection(polys[best]).area
        if heap and gain < -heap[0][0]:
            heapq.heappush(heap, (-gain, best))
            continue
        if gain <= MIN_UNSEEN_M2:
            break
        chosen.append(best)
        unseen = unseen.difference(polys[best])
    parts = [g for g in shapely.get_parts(unseen) if g.area > MIN_UNSEEN_M2]
    if parts:
        # Slivers left by the greedy order: cover each with the node seeing most of it.
        for part in parts:
            best = max(sorted(polys), key=lambda n: polys[n].intersection(part).area)
            if best not in chosen:
                chosen.append(best)
    return tuple(chosen)
