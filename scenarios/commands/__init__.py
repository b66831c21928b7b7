"""One module per ``tether`` subcommand (see ``scenarios.cli``)."""
