"""Pictures of plans: free space, holes, critical points, each drone's numbered route, and for
teams the guard posts, the views that cut the floor (held while the others search) and the
parts they cut it into. With a sensor range, a circle of that radius round every guard post
and every waypoint a drone peeks from (the held views come clipped to the range)."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.patches import Circle, PathPatch
from matplotlib.path import Path as MplPath

from planner.plan_file import Plan

COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")


def _floor_patch(plan: Plan) -> PathPatch:
    verts, codes = [], []
    for ring in (plan.environment.outer, *plan.environment.holes):
        pts = list(ring) + [ring[0]]
        verts += pts
        codes += [MplPath.MOVETO] + [MplPath.LINETO] * (len(pts) - 2) + [MplPath.CLOSEPOLY]
    return PathPatch(MplPath(verts, codes), facecolor="#f4f1ea", edgecolor="#333333", lw=1.2)


def _range_circles(ax, floor, xs, ys, range_m: float, colour: str, *, guard: bool, first: bool) -> None:
    """The sensor range round each of a drone's waypoints (bolder round a guard's post), clipped to the floor."""
    for i, (x, y) in enumerate(zip(xs, ys)):
        circle = ax.add_patch(
            Circle(
                (x, y),
                range_m,
                fill=False,
                edgecolor=colour,
                lw=1.2 if guard else 0.7,
                ls="-" if guard else ":",
                alpha=0.8 if guard else 0.45,
                label=f"sensor range {range_m:g} m" if first and i == 0 else None,
                zorder=3,
            )
        )
        circle.set_clip_path(floor)


def render_plan(
    plan: Plan, path: str | Path, *, critical_points=(), flyable=None, title: str = "", cuts=(), parts=()
) -> None:
    """Write a PNG (or SVG, by suffix) of `plan`; `critical_points` are (x, y) pairs, `cuts`
    the views held at cut points and `parts` the regions they cut the floor into (polygons)."""
    minx, miny, maxx, maxy = plan.environment.polygon.bounds
    w, h = maxx - minx, maxy - miny
    scale = 9.0 / max(w, h, 1e-9)
    # matplotlib's object API: no pyplot and its global figure state
    fig = Figure(figsize=(max(4.0, w * scale + 1.5), max(3.5, h * scale + 1.2)))
    ax = fig.add_subplot()
    floor = _floor_patch(plan)
    ax.add_patch(floor)
    for i, view in enumerate(cuts):
        for g in getattr(view, "geoms", [view]):
            ax.fill(
                *g.exterior.xy,
                facecolor="#9ecae1",
                alpha=0.35,
                edgecolor="#3182bd",
                lw=0.8,
                ls="-.",
                label="held view (cut)" if i == 0 else None,
                zorder=1,
            )
    for i, part in enumerate(parts):
        for g in getattr(part, "geoms", [part]):
            ax.plot(*g.exterior.xy, color="#756bb1", lw=0.8, ls=":", label="part" if i == 0 else None, zorder=2)
        c = part.representative_point()
        ax.annotate(f"P{i + 1}", (c.x, c.y), fontsize=7, color="#756bb1", ha="center", zorder=2)
    if flyable is not None:
        for g in getattr(flyable, "geoms", [flyable]):
            x, y = g.exterior.xy
            ax.plot(x, y, color="#bbbbbb", lw=0.6, ls="--")
    if critical_points:
        xs, ys = zip(*critical_points)
        ax.scatter(xs, ys, s=14, c="#777777", marker="x", lw=1, label="critical points", zorder=3)
    for k, drone in enumerate(plan.drones):
        col = COLOURS[k % len(COLOURS)]
        route_x = [w_.x for w_ in drone.waypoints]
        route_y = [w_.y for w_ in drone.waypoints]
        ax.plot(route_x, route_y, "-", color=col, lw=2, label=f"{drone.id} ({drone.path_length_m:.1f} m)", zorder=4)
        ax.scatter(route_x[:1], route_y[:1], s=90, c=col, marker="*", zorder=5)
        if len(route_x) == 1 and len(plan.drones) > 1:  # a guard: holds its post for the whole search
            ax.scatter(route_x, route_y, s=260, facecolors="none", edgecolors=col, lw=1.5, zorder=5)
            ax.annotate(
                f"{drone.id} guard",
                (route_x[0], route_y[0]),
                textcoords="offset points",
                xytext=(6, -12),
                fontsize=8,
                color=col,
                zorder=6,
            )
        for i, (x, y) in enumerate(zip(route_x, route_y)):
            hold = bool(drone.waypoints[i].wait_for)
            ax.annotate(
                f"{i}{'H' if hold else ''}",
                (x, y),
                textcoords="offset points",
                xytext=(4, 4),
                fontsize=8,
                color=col,
                zorder=6,
            )
        ax.scatter(route_x[1:], route_y[1:], s=16, c=col, zorder=5)
        if plan.sensor_range_m is not None:
            _range_circles(ax, floor, route_x, route_y, plan.sensor_range_m, col, guard=len(route_x) == 1, first=k == 0)
    ax.set_aspect("equal")
    ax.set_xlim(minx - 0.05 * w - 0.2, maxx + 0.05 * w + 0.2)
    ax.set_ylim(miny - 0.05 * h - 0.2, maxy + 0.05 * h + 0.2)
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
