"""Class 1, the library side: :class:`gwcore.outputs.OutputSet` on its own."""

from __future__ import annotations

import pytest
from cli_helpers import snapshot

from gwcore.errors import OutputError
from gwcore.outputs import OutputSet


def test_output_set_failure_removes_only_its_temporaries(tmp_path):
    (tmp_path / "a.txt").write_text("old")
    with pytest.raises(KeyboardInterrupt), OutputSet() as out:
        staged = out.file(tmp_path / "a.txt", "-o")
        staged.write_text("new")
        raise KeyboardInterrupt
    assert snapshot(tmp_path) == {"a.txt": snapshot(tmp_path)["a.txt"]}
    assert (tmp_path / "a.txt").read_text() == "old"


def test_output_set_refuses_an_output_never_written(tmp_path):
    with pytest.raises(OutputError, match="wrote nothing"), OutputSet() as out:
        out.file(tmp_path / "a.txt", "-o")
    assert list(tmp_path.iterdir()) == []
