"""gwogm: the command line of the toolkit (``gwogm COMMAND``).

Each command group lives in its own module (``scenario_cmds``, ``simulate_cmds``,
``map_cmds``, ``score_cmds``, ``run_cmds``, ``validate_cmds``) with a ``register``
function; :func:`gwogm.cli.main` builds the parser and maps errors to exit codes. The
library packages (``scenarios``, ``gwsim``, ``ogm``, ``eval``) never import this one.
"""

from __future__ import annotations

from .cli import main

__all__ = ["main"]
