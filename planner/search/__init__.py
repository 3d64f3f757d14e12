"""The exact one-drone search: shadow components as information states (`shadows`, over the
floor's `space`, its views and the gaps that bound them) and their step relation along a move
(`moves`), critical points (`critical_points`), the visibility graph G_v (`visibility_graph`)
and the surveillance graph G_s searched with Dijkstra (`surveillance`)."""
