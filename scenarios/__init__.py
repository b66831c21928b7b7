"""The ground every stage stands on: scenario records, the strict TOML reader, the bundled
scenario files, coverage (radius, disks, the shared radio tolerances) and the one error
hierarchy.

It imports nothing else of Tether; ``planning``, ``flightsim``, ``telemetry`` and the
application ``tether`` build on it, in that order (``make lint`` enforces it).
"""
