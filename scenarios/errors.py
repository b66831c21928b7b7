"""One error root for Tether. Every message names the offending file, field or value."""

from __future__ import annotations


class TetherError(Exception):
    """Root of every error Tether raises on purpose (bad input, impossible request)."""

    exit_code = 2


class ScenarioError(TetherError):
    """A scenario file is missing, malformed or holds a bad value.

    The message reads ``FILE: KEY: problem`` so a user can fix the file from one line.
    """

    def __init__(self, source: str, key: str | None, problem: str) -> None:
        self.source = source
        self.key = key
        self.problem = problem
        where = f"{source}: {key}: " if key else f"{source}: "
        super().__init__(where + problem)


class InputError(TetherError):
    """A command-line option or API argument is invalid (names the option)."""


class PlanningError(TetherError):
    """A planner cannot handle the request (e.g. an unsupported option for its method)."""
