import time
from planner.floors.floorplan import load_floor
from planner.planning import PlanOptions, make_plan
from planner.plan_file import Endurance
from planner.verifier import verify_plan, format_report
from planner.endurance import flights_s
import sys
f = load_floor(sys.argv[1])
o = make_plan(f, PlanOptions(drones=None, position_error_m=0.3, time_limit_s=120))
p = o.plan
fl = flights_s(p)
print({k: round(b-a,1) for k,(a,b) in fl.items()}, p.stats)
longest = max(b-a for a,b in fl.values())
E = float(sys.argv[2]) if len(sys.argv)>2 else longest/2 + 60
t=time.perf_counter()
o2 = make_plan(f, PlanOptions(drones=None, position_error_m=0.3, time_limit_s=120, endurance=Endurance(E, 60)))
p2=o2.plan
print("E", E, p2.stats)
for r in p2.reliefs: print(r)
for d in p2.drones: print(d.id, d.takeoff_s, d.lands, len(d.waypoints), [ (round(w.x,1),round(w.y,1),[(c.drone,c.waypoint) for c in w.wait_for]) for w in d.waypoints][:3], '...', [(c.drone,c.waypoint) for c in d.waypoints[-1].wait_for])
print({k: round(b-a,1) for k,(a,b) in flights_s(p2).items()})
r = verify_plan(p2)
print("\n".join(format_report(r, "x")))
