"""Flight simulation: a JSBSim airframe flies a :class:`planning.Plan` at V and H.

Only ``flightsim.jsbsim_backend`` imports ``jsbsim``; feet and knots never leave it.
"""
