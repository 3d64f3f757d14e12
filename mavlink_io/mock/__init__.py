"""A mock ArduCopter at the MAVLink level: the vehicle side of the same sans-IO machines, an
injected clock, kinematic flight and fault injection; `runner` serves it on real sockets."""
