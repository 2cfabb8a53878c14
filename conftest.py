"""pytest settings for the whole tree.

The packages' doctests run with the tests (``--doctest-modules`` in pyproject.toml);
the tests' own ``conftest.py`` files hold no doctests, and collecting them as doctest
modules would import several files under the one name ``conftest``.
"""

collect_ignore_glob = ["tests/*/conftest.py"]
