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


def test_ctrl_c_during_a_commit_waits_for_every_output(tmp_path, monkeypatch):
    """A SIGINT sent while the first of two outputs is renamed is delivered only once
    both are in place (before this hold, the second was lost with the staging folder)."""
    import os
    import signal

    import gwcore.outputs

    real_replace = os.replace
    sent = []

    def replace_then_ctrl_c(src, dst):
        real_replace(src, dst)
        if not sent:
            sent.append(dst)
            os.kill(os.getpid(), signal.SIGINT)  # what Ctrl-C sends, between the renames

    monkeypatch.setattr(gwcore.outputs.os, "replace", replace_then_ctrl_c)
    with pytest.raises(KeyboardInterrupt), OutputSet() as out:
        out.file(tmp_path / "a.txt", "-o").write_text("a")
        out.file(tmp_path / "b.txt", "--png").write_text("b")
    assert len(sent) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt"]


def test_uninterrupted_delivers_the_held_interrupt_once_at_the_end():
    import os
    import signal

    from gwcore.atomic import uninterrupted

    steps = []
    with pytest.raises(KeyboardInterrupt):
        with uninterrupted():
            os.kill(os.getpid(), signal.SIGINT)
            os.kill(os.getpid(), signal.SIGINT)
            steps.append("after the signals")
    assert steps == ["after the signals"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    with uninterrupted():  # nothing held: nothing raised
        steps.append("quiet")
    assert steps[-1] == "quiet"
