"""The composed planner for large floors: rooms behind doors (`regions`), what each stop sees
(`views`), the structures a plan is searched over (`structures`), the route check of a tour
(`route_check`) and the composition of rooms' local plans into one tour (`composition`)."""
