"""Helpers of the command-line tests: small scenarios, snapshots, one-line errors.

The dataset is ``paper-lab-plate-v1`` cut to four poses on one arrangement: a few seconds
to simulate (once a session), a few to map.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

#: ``--set`` overrides that make the lab plate small: 4 poses, one arrangement.
SMALL = [
    "--set", "robot.path=[[0.25, 0.3], [0.4, 0.3]]",
    "--set", "robot.arrangements_deg=[0.0]",
]  # fmt: skip
ROOT = Path(__file__).resolve().parents[2]


def snapshot(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` (hidden ones too) -> sha256 of its bytes."""
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_file() or p.is_symlink():
            key = str(p.relative_to(folder))
            out[key] = hashlib.sha256(p.read_bytes()).hexdigest() if p.exists() else "link"
    return out


def one_error_line(err: str, *needles: str) -> str:
    """``err`` is exactly one line starting ``gwogm: error:`` and holding ``needles``."""
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert err.startswith("gwogm: error:"), err
    assert "Traceback" not in err
    for n in needles:
        assert n in err, (n, err)
    return err


def gwogm(*argv: str, **kw: object) -> subprocess.Popen[str]:
    """``python -m gwogm ARGV`` as a child process with this tree on its path."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(  # type: ignore[call-overload]
        [sys.executable, "-m", "gwogm", *argv],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )
