"""``python -m gwogm``: the command line.

After an interrupt the process ends at once with 130 (:func:`os._exit` once the streams
are flushed): the command has already cleaned up, and letting the interpreter finalise
under ``-m`` can turn a KeyboardInterrupt swallowed by a library into an exit by SIGINT
instead of the code :func:`gwogm.cli.main` returned.
"""

import os
import sys

from .cli import EXIT_INTERRUPTED, main

code = main()
if code == EXIT_INTERRUPTED:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)
raise SystemExit(code)
