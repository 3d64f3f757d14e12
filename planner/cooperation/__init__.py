"""Multi-drone planning: static-guard cover, team moves with static guards, delegation points,
G_v cuts, and the team search that turns them into a synchronised `pursuit-plan/1`."""
