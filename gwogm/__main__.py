"""``python -m gwogm``: the command line."""

from .cli import main

raise SystemExit(main())
