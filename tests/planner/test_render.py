"""The plan picture: what is drawn where, read back from the PNG's pixels."""

from PIL import Image, ImageColor

from planner import render
from planner.floors.catalogue import pillar_room
from planner.plan_file import DronePlan, Plan, Waypoint

FLOOR = pillar_room(8.0, 2.0)  # 8 x 8 m, a 2 x 2 m pillar in the middle


def _plan(sensor_range_m=None) -> Plan:
    route = (Waypoint(1.0, 1.0), Waypoint(7.0, 1.0), Waypoint(7.0, 7.0))
    return Plan(environment=FLOOR, drones=(DronePlan("d1", route),), sensor_range_m=sensor_range_m)


def _xy_px(x_m: float, y_m: float) -> tuple[int, int]:
    """Where a floor point is drawn: north up, the floor's longer side PLAN_PX wide."""
    px_per_m = render.PLAN_PX / 8.0
    return round(render.MARGIN_PX + x_m * px_per_m), round(render.MARGIN_PX + render.TITLE_PX + (8.0 - y_m) * px_per_m)


def _pixel(image: Image.Image, x_m: float, y_m: float) -> tuple[int, int, int]:
    return image.getpixel(_xy_px(x_m, y_m))[:3]


def _near(colour, name: str, tol: int = 40) -> bool:
    return all(abs(a - b) <= tol for a, b in zip(colour, ImageColor.getrgb(name)))


def _drawn(image: Image.Image, x_m: float, y_m: float, name: str) -> bool:
    """Whether `name` is drawn within a pixel of the point (lines are anti-aliased)."""
    col, row = _xy_px(x_m, y_m)
    return any(_near(image.getpixel((col + dc, row + dr))[:3], name) for dr in (-1, 0, 1) for dc in (-1, 0, 1))


def test_floor_pillar_and_route_are_where_the_plan_puts_them(tmp_path):
    path = tmp_path / "plan.png"
    render.render_plan(_plan(), path, critical_points=[(3.0, 3.0)], title="pillar room")
    image = Image.open(path)
    assert image.format == "PNG"
    assert image.width > render.PLAN_PX + render.LEGEND_PX and image.height > render.PLAN_PX
    assert _near(_pixel(image, 2.0, 6.0), render.FLOOR, tol=3)  # free space, nothing drawn
    assert _near(_pixel(image, 4.0, 4.0), "#ffffff", tol=3)  # inside the pillar: not free space
    assert _drawn(image, 4.0, 1.0, render.COLOURS[0])  # on the route's first leg
    assert _drawn(image, 7.0, 4.0, render.COLOURS[0])  # on its second leg
    assert not _drawn(image, 4.0, 7.0, render.COLOURS[0])  # no leg there
    assert _drawn(image, 3.0, 3.0, render.CRITICAL)


def test_sensor_range_circles_are_clipped_to_the_floor(tmp_path):
    path = tmp_path / "plan.png"
    render.render_plan(_plan(sensor_range_m=1.5), path)
    image = Image.open(path)
    # The circle of radius 1.5 m round (7, 7) crosses the wall at x = 8: drawn inside only.
    assert _drawn(image, 7.0 + 1.5 * 0.6, 7.0 - 1.5 * 0.8, "#e9a8a7")  # red at 45 % on the floor colour
    assert _near(_pixel(image, 7.0 + 1.5, 7.0), "#ffffff", tol=3)  # that circle's point beyond the wall


def test_waypoint_labels_of_a_cluster_do_not_pile_up():
    """Six waypoints a few centimetres apart: each label finds a spot clear of the others and
    of the marks (every label can be read, "3" too)."""
    canvas = render._Canvas((0.0, 0.0, 8.0, 8.0), (1200, 1000), render.MARGIN_PX, render.MARGIN_PX)
    points = [(4.0 + 0.04 * k, 4.0 + 0.03 * (k % 2)) for k in range(6)]
    for xy in points:
        canvas.dot(xy, 2.6, "#d62728")
    boxes = [canvas.label(xy, str(k), "#d62728") for k, xy in enumerate(points)]
    for i, a in enumerate(boxes):
        assert not any(render._overlap(a, b) for b in boxes[i + 1 :]), i
        assert not any(render._overlap(a, canvas.taken[j]) for j in range(len(points)))  # no dot hidden


def test_the_start_star_has_a_legend_row(tmp_path):
    path = tmp_path / "plan.png"
    render.render_plan(_plan(), path)
    image = Image.open(path)
    left = render.MARGIN_PX + render.PLAN_PX + 20
    row_y = render.MARGIN_PX + render.TITLE_PX + render.ROW_PX + 8  # the row after d1's route
    assert _near(image.getpixel((left + 10, row_y))[:3], render.WALL)
