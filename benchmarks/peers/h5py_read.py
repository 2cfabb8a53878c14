"""The h5py peer of ``gwogm map DATA.h5``: read every A-scan of the dataset, nothing else.

    python -m benchmarks.peers.h5py_read DATA.h5

The floor of any mapper that reads the A-scans: start Python, import NumPy and h5py,
decompress ``f["ascan"][...]`` into memory. Prints the number of bytes read.
"""

from __future__ import annotations

import sys

import h5py


def main(argv: list[str]) -> int:
    (path,) = argv
    with h5py.File(path, "r") as f:
        a = f["ascan"][...]
    print(a.nbytes)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
