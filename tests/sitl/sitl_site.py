"""Where and how fast the SITL tests fly (a module of its own: every test folder has a `conftest`)."""

SPEEDUP = 5.0
ORIGIN = "45.1885,5.7245,200"
HOME = ORIGIN + ",0"
