"""Deliberation protocol, live fleet manager and the `fleet` command line."""
