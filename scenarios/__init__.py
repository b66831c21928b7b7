"""Scenario files (typed records read from TOML) and the plan -> fly -> measure -> log runner.

Layering (imports point one way): ``scenarios.model`` and ``scenarios.errors`` sit at the
bottom and import nothing of Tether; ``planning`` builds on them; ``flightsim`` on planning's
records; ``telemetry`` on both; ``scenarios.runner`` and ``scenarios.cli`` sit on top.
"""
