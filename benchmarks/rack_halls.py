"""Write random rack halls (floors in local metres) for the team planner's fewest-drones runs.

    python benchmarks/rack_halls.py OUTDIR [--seed S] [-n N]
    python benchmarks/plan_floors.py OUTDIR --drones auto

Each hall is 18-32 m by 16-30 m with 2-5 parallel racks of random length (ends staggered,
aisles 2-3.5 m) and up to two 0.6 m pillars beside them, the shape of the warehouse witness
`../shared/floorplans/witnesses/rack-hall-pillar.json`: every one has a hole, so the lower
bound is 2 drones, and plan_floors says how many halls the planner clears with 2.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
from pathlib import Path


def _box(x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    """A rectangle as a hole ring (clockwise), rounded to 0.1 mm."""
    x0, y0, x1, y1 = (round(v, 4) for v in (x0, y0, x1, y1))
    return [[x0, y0], [x0, y1], [x1, y1], [x1, y0]]


def rack_hall(rng: random.Random, name: str) -> dict:
    width, depth = rng.uniform(18, 32), rng.uniform(16, 30)
    holes = []
    x = rng.uniform(1.8, 3.5)
    for _ in range(rng.randint(2, 5)):
        rack = rng.uniform(0.9, 1.5)
        if x + rack > width - 6:
            break
        holes.append(_box(x, rng.uniform(2.0, 4.5), x + rack, depth - rng.uniform(2.5, 5.0)))
        x += rack + rng.uniform(2.0, 3.5)
    for k in range(rng.randint(0, 2)):  # one pillar in the lower half, one in the upper
        px = rng.uniform(x + 1.5, width - 2)
        py = rng.uniform(3, depth / 2 - 1) if k == 0 else rng.uniform(depth / 2 + 1, depth - 3)
        if px + 0.6 < width - 1.0:
            holes.append(_box(px, py, px + 0.6, py + 0.6))
    w, d = round(width, 4), round(depth, 4)
    return {"name": name, "units": "m", "outer": [[0, 0], [w, 0], [w, d], [0, d]], "holes": holes}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("outdir")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("-n", type=int, default=24, help="how many halls (default 24)")
    args = ap.parse_args()
    out = Path(args.outdir)
    out.mkdir(parents=True, exist_ok=True)
    rng = random.Random(args.seed)
    for k in range(args.n):
        name = f"hall-{args.seed}-{k:02d}"
        (out / f"{name}.json").write_text(json.dumps(rack_hall(rng, name)) + "\n")
    print(f"wrote {args.n} rack halls to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
