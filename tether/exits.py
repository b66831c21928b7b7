"""The command line's exit codes, one list for every command."""

from __future__ import annotations

#: The command did what was asked and the answer is good (a feasible plan, a pass).
OK = 0
#: Bad input: one line on stderr names the file, key or option (``TetherError.exit_code``).
BAD_INPUT = 2
#: No feasible plan: nothing to fly (``plan`` still prints its answer).
INFEASIBLE = 3
#: The flight broke the rules: a flown outage over the limit, a short reconnection, or a
#: flight that did not complete (``run``, ``fly``, ``review``, ``sweep``).
FAILED = 4
#: Interrupted by Ctrl-C (SIGINT): 128 + 2, as shells report it. One line, ``interrupted``;
#: a run's logs are closed with what was flown and its output folder unlocked.
INTERRUPTED = 130
#: Terminated (SIGTERM, e.g. ``kill`` or a job scheduler): 128 + 15, handled like Ctrl-C
#: (one line, ``terminated``, the logs closed).
TERMINATED = 143
