import sys; sys.path.insert(0, "tests/verifier")
from dataclasses import replace
from verifier_helpers import plan, ring_corridor, CELL_M
from planner.endurance import fit_endurance, flights_s
from planner.plan_file import Endurance, WaitFor
from planner.floors.flyable import flyable_space
from planner.verifier import verify_plan, format_report
p = plan(ring_corridor(), [(1, 1), (9, 1), (9, 9)], [(1, 5)])
print("\n".join(format_report(verify_plan(p, cell_m=CELL_M), "orig")))
fly = flyable_space(p.environment, 0.3).reachable
f = fit_endurance(p, Endurance(16, 2), fly, pad=(1, 9))
for r in f.reliefs: print(r)
for d in f.drones: print(d)
print(flights_s(f))
print("\n".join(format_report(verify_plan(f, cell_m=CELL_M), "fit")))
g = f.drone("d2")
relief = next(r for r in f.reliefs if r.relieved == "d2")
broken = replace(f, drones=tuple(replace(d, waypoints=(*d.waypoints[:-1], replace(d.waypoints[-1], wait_for=()))) if d.id == "d2" else d for d in f.drones))
print("\n".join(format_report(verify_plan(broken, cell_m=CELL_M), "broken")))
