"""Tether, the application: the command line, the runner, the telemetry worker and sweeps.

It sits on top of the stages and nothing imports it::

    scenarios  ->  planning  ->  flightsim  ->  telemetry  ->  tether
    Scenario       Plan          FlownTrack     LinkTrace,      cli, commands/, run (plan ->
    (records,                                   Verdict,        fly -> measure -> log), worker,
    reader,                                     Summary, logs   sweep, options
    errors)

``make lint`` enforces the layers with import-linter (``[tool.importlinter]`` in
``pyproject.toml``).
"""
