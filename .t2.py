import time, sys
from planner.floors.buildings import corridor_office
from planner.planning import PlanOptions, make_plan
from planner.plan_file import Endurance
from planner.verifier import verify_plan, format_report
from planner.endurance import flights_s
f = corridor_office(int(sys.argv[1]))
opts = dict(drones=1, position_error_m=0.3, time_limit_s=300)
t=time.perf_counter(); o = make_plan(f, PlanOptions(**opts)); print("plan", time.perf_counter()-t)
p = o.plan
fl = flights_s(p)
print({k: round(b-a,1) for k,(a,b) in fl.items()}, p.stats)
longest = max(b-a for a,b in fl.values())
E = longest/2 + 60
t=time.perf_counter()
o2 = make_plan(f, PlanOptions(**opts, endurance=Endurance(E, 60)))
print("plan+fit", time.perf_counter()-t)
p2=o2.plan
print("E", E, p2.stats)
for r in p2.reliefs: print(r)
for d in p2.drones: print(d.id, d.takeoff_s, d.lands, len(d.waypoints), [ (round(w.x,1),round(w.y,1),[(c.drone,c.waypoint) for c in w.wait_for]) for w in d.waypoints][:3], '...', [(c.drone,c.waypoint) for c in d.waypoints[-1].wait_for])
print({k: round(b-a,1) for k,(a,b) in flights_s(p2).items()})
t=time.perf_counter()
r = verify_plan(p2)
print("verify", time.perf_counter()-t)
print("\n".join(format_report(r, "x")))
