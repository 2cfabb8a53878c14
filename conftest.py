"""pytest settings for the whole tree.

The packages' doctests run with the tests (``--doctest-modules`` in pyproject.toml);
the tests' own ``conftest.py`` files hold no doctests, and collecting them as doctest
modules would import several files under the one name ``conftest``.
"""

from __future__ import annotations

import importlib.util

collect_ignore_glob = ["tests/*/conftest.py"]
# the Gymnasium environment is the optional extra [gym]: without it its module is not
# collected (tests/explore/test_env.py skips itself)
if importlib.util.find_spec("gymnasium") is None:
    collect_ignore_glob.append("explore/env.py")
