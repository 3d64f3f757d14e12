"""Pictures of plans: free space, holes, critical points, each drone's numbered route, and for
teams the guard posts, the views that cut the floor (held while the others search) and the
parts they cut it into. With a sensor range, a circle of that radius round every guard post
and every waypoint a drone peeks from (the held views come clipped to the range).

Drawn with Pillow at twice the size and halved (anti-aliasing), north up, with a scale bar
and a legend: a picture costs a few tens of milliseconds, where a plotting library's import
alone took longer than planning a house.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path

from PIL import Image, ImageColor, ImageDraw, ImageFont

from planner.plan_file import Plan

COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")
FLOOR, WALL, CUT, CUT_EDGE = "#f4f1ea", "#333333", "#9ecae1", "#3182bd"
PART, FLYABLE, CRITICAL = "#756bb1", "#bbbbbb", "#777777"
SS = 2  # drawn at SS x the size, then reduced
PNG_COMPRESS_LEVEL = 3  # zlib: half the time of the default 6, for a file about a quarter larger
PLAN_PX = 900  # the floor's longer side, in the final picture
MARGIN_PX, LEGEND_PX, TITLE_PX, ROW_PX = 30, 230, 34, 18

XY = tuple[float, float]


class _Canvas:
    """World metres to supersampled pixels (y up), and drawing in those units."""

    def __init__(self, bounds: tuple[float, float, float, float], size_px: tuple[int, int], left_px: int, top_px: int):
        minx, miny, maxx, maxy = bounds
        self.scale = SS * PLAN_PX / max(maxx - minx, maxy - miny, 1e-9)
        self.minx, self.maxy = minx, maxy
        self.left, self.top = SS * left_px, SS * top_px
        self.image = Image.new("RGB", (SS * size_px[0], SS * size_px[1]), "white")
        self.draw = ImageDraw.Draw(self.image)
        self.taken: list[tuple[float, float, float, float]] = []  # labels' and marks' boxes, in pixels

    def px(self, xy: XY) -> XY:
        return (self.left + (xy[0] - self.minx) * self.scale, self.top + (self.maxy - xy[1]) * self.scale)

    def pts(self, coords: Iterable) -> list[XY]:
        return [self.px((float(c[0]), float(c[1]))) for c in coords]

    def font(self, size_px: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
        return ImageFont.load_default(size=SS * size_px)

    def line(self, coords: Iterable, colour: str, width_px: float, dash_px: tuple[float, float] | None = None) -> None:
        pts = self.pts(coords)
        width = max(1, round(SS * width_px))
        if dash_px is None:
            self.draw.line(pts, fill=colour, width=width, joint="curve")
            return
        on, off = SS * dash_px[0], SS * dash_px[1]
        for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
            length = math.hypot(x1 - x0, y1 - y0)
            s = 0.0
            while s < length:
                e = min(s + on, length)
                a, b = s / length, e / length
                self.draw.line(
                    [(x0 + a * (x1 - x0), y0 + a * (y1 - y0)), (x0 + b * (x1 - x0), y0 + b * (y1 - y0))],
                    fill=colour,
                    width=width,
                )
                s = e + off

    def dot(self, xy: XY, radius_px: float, fill: str | None, outline: str | None = None, width_px: float = 1) -> None:
        x, y = self.px(xy)
        r = SS * radius_px
        if fill is not None:
            self.taken.append((x - r, y - r, x + r, y + r))
        self.draw.ellipse([x - r, y - r, x + r, y + r], fill=fill, outline=outline, width=max(1, round(SS * width_px)))

    def cross(self, xy: XY, radius_px: float, colour: str) -> None:
        x, y = self.px(xy)
        r, w = SS * radius_px, SS
        self.draw.line([(x - r, y - r), (x + r, y + r)], fill=colour, width=w)
        self.draw.line([(x - r, y + r), (x + r, y - r)], fill=colour, width=w)

    def star(self, xy: XY, radius_px: float, colour: str) -> None:
        x, y = self.px(xy)
        self.star_px(x, y, radius_px, colour)
        r = SS * radius_px
        self.taken.append((x - r, y - r, x + r, y + r))

    def star_px(self, x: float, y: float, radius_px: float, colour: str) -> None:
        pts = []
        for k in range(10):
            r = SS * radius_px * (1.0 if k % 2 == 0 else 0.42)
            a = math.pi / 2 + k * math.pi / 5
            pts.append((x + r * math.cos(a), y - r * math.sin(a)))
        self.draw.polygon(pts, fill=colour, outline="white")

    def text(self, xy_px: XY, text: str, colour: str, size_px: int, anchor: str = "la") -> None:
        self.draw.text(xy_px, text, fill=colour, font=self.font(size_px), anchor=anchor)

    def label(
        self, xy: XY, text: str, colour: str, offset_px: XY = (4, -4), size_px: int = 11
    ) -> tuple[float, float, float, float]:
        """A label by `xy`: at `offset_px` (x right, y down), else the first of the mirrored and
        farther offsets whose box is clear of the labels and marks drawn; its box, in pixels."""
        x, y = self.px(xy)
        font = self.font(size_px)
        ox, oy = abs(offset_px[0]), abs(offset_px[1])
        first = (1 if offset_px[0] >= 0 else -1, 1 if offset_px[1] >= 0 else -1)
        signs = [first] + [s for s in ((1, -1), (-1, -1), (1, 1), (-1, 1)) if s != first]

        def spots():
            for far in (1.0, 2.5, 4.5):
                for sx, sy in signs:
                    at = (x + SS * sx * ox * far, y + SS * sy * oy * far)
                    anchor = ("l" if sx > 0 else "r") + ("a" if sy > 0 else "d")
                    yield at, anchor, self.draw.textbbox(at, text, font=font, anchor=anchor)

        at, anchor, box = next(
            (spot for spot in spots() if not any(_overlap(spot[2], t) for t in self.taken)), next(spots())
        )
        self.draw.text(at, text, fill=colour, font=font, anchor=anchor, stroke_width=SS, stroke_fill="white")
        self.taken.append(box)
        return box

    def overlay(self, polygons: Sequence, fill: tuple[int, int, int, int]) -> None:
        """Fill `polygons` (shapely) translucently."""
        layer = Image.new("RGBA", self.image.size, (0, 0, 0, 0))
        d = ImageDraw.Draw(layer)
        for poly in polygons:
            for g in getattr(poly, "geoms", [poly]):
                if g.geom_type == "Polygon" and not g.is_empty:
                    d.polygon(self.pts(g.exterior.coords), fill=fill)
        self.image.paste(layer, (0, 0), layer)

    def mask(self, rings: Sequence[Sequence], holes: Sequence[Sequence]) -> Image.Image:
        m = Image.new("L", self.image.size, 0)
        d = ImageDraw.Draw(m)
        for ring in rings:
            d.polygon(self.pts(ring), fill=255)
        for ring in holes:
            d.polygon(self.pts(ring), fill=0)
        return m


def render_plan(
    plan: Plan,
    path: str | Path,
    *,
    critical_points=(),
    flyable=None,
    title: str = "",
    cuts=(),
    parts=(),
    part_labels: Sequence[str] = (),
    part_name: str = "part",
) -> None:
    """Write a PNG of `plan`; `critical_points` are (x, y) pairs, `cuts` the views held at cut
    points and `parts` the regions they cut the floor into (shapely polygons), labelled
    `part_labels` (default P1, P2, ...) and named `part_name` in the legend."""
    env = plan.environment
    minx, miny, maxx, maxy = env.polygon.bounds
    scale = PLAN_PX / max(maxx - minx, maxy - miny, 1e-9)
    plan_w, plan_h = math.ceil((maxx - minx) * scale), math.ceil((maxy - miny) * scale)
    rows = (
        len(plan.drones)
        + bool(plan.drones)
        + sum(map(bool, (cuts, parts, flyable is not None, critical_points, plan.sensor_range_m)))
    )
    size = (plan_w + 2 * MARGIN_PX + LEGEND_PX, max(plan_h, ROW_PX * rows) + 2 * MARGIN_PX + TITLE_PX + 20)
    c = _Canvas((minx, miny, maxx, maxy), size, MARGIN_PX, MARGIN_PX + TITLE_PX)
    floor_mask = c.mask([env.outer], env.holes)
    c.image.paste(Image.new("RGB", c.image.size, FLOOR), (0, 0), floor_mask)
    for ring in (env.outer, *env.holes):
        c.line([*ring, ring[0]], WALL, 1.4)
    legend: list[tuple[str, str, str]] = []  # (colour, kind, text)
    if cuts:
        c.overlay(cuts, (0x9E, 0xCA, 0xE1, 110))
        for view in cuts:
            for g in getattr(view, "geoms", [view]):
                c.line(g.exterior.coords, CUT_EDGE, 0.9, dash_px=(6, 3))
        legend.append((CUT_EDGE, "area", "held view (cut)"))
    for i, part in enumerate(parts):
        for g in getattr(part, "geoms", [part]):
            c.line(g.exterior.coords, PART, 0.9, dash_px=(2, 3))
        p = part.representative_point()
        x, y = c.px((p.x, p.y))
        c.text((x, y), part_labels[i] if i < len(part_labels) else f"P{i + 1}", PART, 10, anchor="mm")
    if parts:
        legend.append((PART, "dots", part_name))
    if flyable is not None:
        for g in getattr(flyable, "geoms", [flyable]):
            c.line(g.exterior.coords, FLYABLE, 0.7, dash_px=(5, 4))
        legend.append((FLYABLE, "dash", "flyable (clearance)"))
    for xy in critical_points:
        c.cross(xy, 3.5, CRITICAL)
    if critical_points:
        legend.append((CRITICAL, "cross", "critical points"))
    if plan.sensor_range_m is not None:
        _range_circles(c, plan, floor_mask)
        legend.append((WALL, "ring", f"sensor range {plan.sensor_range_m:g} m"))
    guards = {d.id for d in plan.drones if len(d.waypoints) == 1 and len(plan.drones) > 1}  # hold a post throughout
    for k, drone in enumerate(plan.drones):
        col = COLOURS[k % len(COLOURS)]
        route = [(w.x, w.y) for w in drone.waypoints]
        if len(route) > 1:
            c.line(route, col, 2.2)
        for xy in route[1:]:
            c.dot(xy, 2.6, col)
        if drone.id in guards:
            c.dot(route[0], 9, None, outline=col, width_px=1.6)
        c.star(route[0], 7.5, col)
        legend.append(
            (col, "route", f"{drone.id} ({drone.path_length_m:.1f} m)" + (", guard" if drone.id in guards else ""))
        )
    for k, drone in enumerate(plan.drones):  # labels last: clear of every route's marks
        col = COLOURS[k % len(COLOURS)]
        if drone.id in guards:
            c.label((drone.waypoints[0].x, drone.waypoints[0].y), f"{drone.id} guard", col, offset_px=(8, 16))
        labels: dict[tuple[float, float], list[str]] = {}  # a point passed twice gets one label, "4,8"
        for i, w in enumerate(drone.waypoints):
            labels.setdefault((round(w.x, 3), round(w.y, 3)), []).append(f"{i}{'H' if w.wait_for else ''}")
        for xy, names in labels.items():
            c.label(xy, ",".join(names), col)
    if plan.drones:
        legend.append((WALL, "star", "start (waypoint 0)"))
    _legend(c, legend, MARGIN_PX + plan_w + 20, MARGIN_PX + TITLE_PX)
    _scale_bar(c, scale, MARGIN_PX, MARGIN_PX + TITLE_PX + plan_h + 12)
    if title:
        c.text((SS * MARGIN_PX, SS * 10), title, "#000000", 14)
    c.image.reduce(SS).save(path, compress_level=PNG_COMPRESS_LEVEL)


def render_panels(pictures: Sequence[str | Path], path: str | Path, *, title: str = "", columns: int = 2) -> None:
    """One PNG of several pictures (a building's levels, each drawn by `render_plan`), tiled
    `columns` to a row in the order given, each scaled to the narrowest's width."""
    images = [Image.open(p).convert("RGB") for p in pictures]
    if not images:
        raise ValueError("no picture to tile")
    width = min(im.width for im in images)
    images = [im if im.width == width else im.resize((width, round(im.height * width / im.width))) for im in images]
    cols = max(1, min(columns, len(images)))
    rows = [images[k : k + cols] for k in range(0, len(images), cols)]
    heights = [max(im.height for im in row) for row in rows]
    sheet = Image.new(
        "RGB", (cols * width + (cols + 1) * MARGIN_PX, sum(heights) + TITLE_PX + (len(rows) + 1) * 10), "white"
    )
    y = TITLE_PX
    for row, h in zip(rows, heights):
        for k, im in enumerate(row):
            sheet.paste(im, (MARGIN_PX + k * (width + MARGIN_PX), y))
        y += h + 10
    if title:
        ImageDraw.Draw(sheet).text((MARGIN_PX, 8), title, fill="#000000", font=ImageFont.load_default(size=16))
    sheet.save(path, compress_level=PNG_COMPRESS_LEVEL)


def _overlap(a: tuple[float, float, float, float], b: tuple[float, float, float, float]) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _range_circles(c: _Canvas, plan: Plan, floor_mask: Image.Image) -> None:
    """The sensor range round each waypoint (bolder round a guard's post), clipped to the floor."""
    r_m = plan.sensor_range_m
    assert r_m is not None
    layer = Image.new("RGBA", c.image.size, (0, 0, 0, 0))
    d = ImageDraw.Draw(layer)
    r = r_m * c.scale
    for k, drone in enumerate(plan.drones):
        rgb = ImageColor.getrgb(COLOURS[k % len(COLOURS)])[:3]
        guard = len(drone.waypoints) == 1
        for w in drone.waypoints:
            x, y = c.px((w.x, w.y))
            d.ellipse(
                [x - r, y - r, x + r, y + r], outline=(*rgb, 205 if guard else 115), width=SS * (2 if guard else 1)
            )
    layer.putalpha(Image.composite(layer.getchannel("A"), Image.new("L", layer.size, 0), floor_mask))
    c.image.paste(layer, (0, 0), layer)


def _legend(c: _Canvas, rows: list[tuple[str, str, str]], left_px: int, top_px: int) -> None:
    for i, (colour, kind, text) in enumerate(rows):
        x, y = SS * left_px, SS * (top_px + ROW_PX * i + 8)
        if kind == "area":
            c.draw.rectangle([x, y - 5 * SS, x + 20 * SS, y + 5 * SS], fill=CUT, outline=colour)
        elif kind == "cross":
            c.draw.line([(x + 6 * SS, y - 4 * SS), (x + 14 * SS, y + 4 * SS)], fill=colour, width=SS)
            c.draw.line([(x + 6 * SS, y + 4 * SS), (x + 14 * SS, y - 4 * SS)], fill=colour, width=SS)
        elif kind == "star":
            c.star_px(x + 10 * SS, y, 6, colour)
        elif kind == "ring":
            c.draw.ellipse([x + 4 * SS, y - 6 * SS, x + 16 * SS, y + 6 * SS], outline=colour, width=SS)
        else:
            width = 2 * SS if kind == "route" else SS
            step = {"route": 20, "dash": 5, "dots": 2}[kind] * SS
            for s in range(0, 20 * SS, step + (0 if kind == "route" else 3 * SS)):
                c.draw.line([(x + s, y), (x + min(s + step, 20 * SS), y)], fill=colour, width=width)
        c.text((x + 26 * SS, y), text, colour if kind == "route" else "#333333", 11, anchor="lm")


def _scale_bar(c: _Canvas, px_per_m: float, left_px: int, top_px: int) -> None:
    """A bar of a round length (1, 2 or 5 x 10^k m) near a fifth of the picture, and the axes."""
    target_m = PLAN_PX / px_per_m / 5
    k = 10 ** math.floor(math.log10(target_m))
    length_m = max(m * k for m in (1, 2, 5) if m * k <= target_m) if target_m >= k else k
    x, y, w = SS * left_px, SS * top_px, length_m * px_per_m * SS
    c.draw.line([(x, y), (x + w, y)], fill=WALL, width=2 * SS)
    for t in (x, x + w):
        c.draw.line([(t, y - 4 * SS), (t, y + 4 * SS)], fill=WALL, width=SS)
    c.text((x + w + 8 * SS, y), f"{length_m:g} m   (x east, y north)", WALL, 11, anchor="lm")
