"""The dataset as ogm reads it: the floor's reader, :mod:`gwcore.dataset_file`.

ogm maps any file in the ``gwogm.dataset`` format, measured or simulated; it never
reads ``truth`` (the reader loads it only on access, and ogm does not access it).
"""

from __future__ import annotations

from gwcore.dataset_file import AScans, Dataset, Truth, read_dataset
from gwcore.hashing import sha256_file as sha256_of

__all__ = ["AScans", "Dataset", "Truth", "read_dataset", "sha256_of"]
