"""Geometry the searches share: visibility casts in a floor (`visibility`) and the robust views
of a drone anywhere within its position error (`robust`)."""
