"""Telemetry: the link along the flown track, MCAP logs and rerun recordings."""
