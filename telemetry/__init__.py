"""Telemetry: the link along the flown track, MCAP logs and rerun recordings.

Data flows one way through frozen records: ``FlownTrack -> LinkTrace -> Verdict``; the sinks
consume finished results and nothing here prints.

Public API
----------
:func:`telemetry.link.evaluate`
    ``(track, scenario, rng) -> LinkTrace``: SNR to every station at every sample, the best
    station, connected or not, handovers, and outage runs / connected stretches with their
    ends located between samples (exactly for free space).
:mod:`telemetry.channel`
    The link models behind :class:`~telemetry.channel.LinkModel`: ``free-space``,
    ``3gpp-rma-av``, ``3gpp-uma-av`` (TR 36.777), optional 3GPP sector antennas.
:func:`telemetry.verdict.judge`, :func:`~telemetry.verdict.judge_run`
    The verdict: ``tau_max``, ``tau_min``, planned beside flown.
:func:`telemetry.verdict.summary`
    The ``summary.json`` object.
:func:`telemetry.mcap_log.write_log` / :func:`~telemetry.mcap_log.read_log`
    The MCAP seam (the only module importing ``mcap``); the reader survives truncation.
:func:`telemetry.rerun_log.write_recording`
    The rerun seam (the only module importing ``rerun``).
:func:`telemetry.review.review_log`, :func:`telemetry.replay.replay`
    Re-measure a run from its log alone; rebuild its recording from the log alone.
:func:`telemetry.plot.save_review_plot`
    The review figure (the only module importing ``matplotlib``).

The log (one per run, opens in Foxglove; times are simulation nanoseconds)
--------------------------------------------------------------------------
================ ======================== =========================================================
topic            schema                   content
================ ======================== =========================================================
``/plan``        ``tether.Plan``          the plan as ``tether plan --json`` prints it
``/scene``       ``foxglove.SceneUpdate`` stations, coverage circles at ``H``, area, plan; then the
                                          flown path, one piece per simulated second, by link state
``/uav/fix``     ``foxglove.LocationFix`` true position, WGS84, at ``[gnss] rate_hz``
``/uav/pose``    ``foxglove.PoseInFrame`` true pose in frame ``enu``, every sample
``/link/snr``    ``tether.LinkSnr``       SNR to every station (channel metadata ``stations``
                                          names them), the best, ``S_min``
``/link/state``  ``tether.LinkState``     connected, serving station, current outage (s)
``/link/outage`` ``tether.LinkOutage``    one per outage run, at its end
``/summary``     ``tether.Summary``       the verdict (``summary.json``)
================ ======================== =========================================================

Attachment ``scenario.toml`` (the scenario file's text) and metadata ``tether.run`` (method,
airframe, link model, seed, limits) come first, so a cut log keeps them; metadata
``tether.flight`` (the flight status and its reason) comes last.
"""
