"""The exact one-drone search: shadow components as information states and their step
relation (`shadows`), critical points (`critical_points`), the visibility graph G_v
(`visibility_graph`) and the surveillance graph G_s searched with Dijkstra (`surveillance`)."""
