"""Classes 6 and 7: two writers of one file, and Ctrl-C.

Child processes (``python -m gwogm``): the second ``simulate -o same.h5`` is refused at
once with one line and touches nothing, the first finishes; SIGINT to the process group
(what Ctrl-C sends) during ``simulate --workers 2`` or ``map`` gives one line, exit 130,
and leaves only resumable state.
"""

from __future__ import annotations

import contextlib
import os
import signal
import time
from pathlib import Path

import h5py
import pytest
from cli_helpers import gwogm, snapshot

pytestmark = pytest.mark.slow

#: the lab plate's whole path on two arrangements (10-20 s): long enough to be caught in
#: the middle.
MEDIUM = ["--set", "robot.arrangements_deg=[0.0, 90.0]"]
#: Four times MEDIUM's poses (~270): the writer shows its progress every 8 poses, and the
#: first run must still be writing when the second has started and been refused.
LONG = [*MEDIUM, "--set", "robot.step=0.0125"]


def _wait_for(pred, timeout: float = 300.0) -> None:
    t0 = time.monotonic()
    while not pred():
        assert time.monotonic() - t0 < timeout, "timed out"
        time.sleep(0.05)


def _poses_done(part: Path) -> int:
    try:
        with h5py.File(part, "r", locking=False) as f:
            return int(f.attrs.get("_poses_done", 0))
    except (OSError, KeyError):
        return 0


def test_second_writer_is_refused_at_once_and_the_first_finishes(tmp_path):
    out = tmp_path / "same.h5"
    part = tmp_path / "same.h5.part"
    first = gwogm("simulate", "paper-lab-plate-v1", "-o", str(out), "--workers", "1",
                  "--quiet", *LONG)  # fmt: skip
    try:
        _wait_for(lambda: _poses_done(part) >= 1)
        before = part.stat().st_size
        t0 = time.monotonic()
        second = gwogm("simulate", "paper-lab-plate-v1", "-o", str(out), "--workers", "1",
                       "--quiet", *LONG)  # fmt: skip
        _, err = second.communicate(timeout=120)
        assert second.returncode == 2, err
        assert err.count("\n") == 1 and "another run is writing" in err, err
        assert time.monotonic() - t0 < 60
        assert first.poll() is None, "the first run ended before the second was refused"
        assert part.stat().st_size >= before  # not emptied
        _, err1 = first.communicate(timeout=300)
        assert first.returncode == 0, err1
    finally:
        first.kill()
    import ogm

    assert len(ogm.read_dataset(out).pose) > 16
    assert sorted(p.name for p in tmp_path.iterdir()) == ["same.h5"]


def _short_run():
    import scenarios
    from gwsim.dataset import DatasetContent, reflector_columns
    from gwsim.simulate import PoseSimulator

    s = scenarios.load("paper-lab-plate-v1", {"robot.path": [[0.25, 0.3], [0.4, 0.3]]})
    sim = PoseSimulator(s)
    content = DatasetContent(
        attrs=sim.file_attrs(0), time=sim.time, pose=sim.poses,
        arrangement=sim.arrangements, receiver_offset=sim.receivers,
        generator_offset=sim.generator, excitation=sim.synth.excitation,
        reference=sim.synth.reference, reflectors=reflector_columns(scenarios.reflectors(s)),
    )  # fmt: skip
    return sim, content


def test_writer_lock_is_exclusive_and_released(tmp_path):
    """In one process: a second open is refused, the first close frees the file, and a
    resume after it (the state a killed run leaves) works."""
    from gwcore.errors import OutputError
    from gwsim.dataset import DatasetWriter

    sim, content = _short_run()
    out = tmp_path / "d.h5"
    w = DatasetWriter.open(out, content)
    w.write_pose(0, sim.run_pose(0, 0).ascan, sim.run_pose(0, 0).arrivals)
    size = (tmp_path / "d.h5.part").stat().st_size
    with pytest.raises(OutputError, match="another run is writing"):
        DatasetWriter.open(out, content)
    with pytest.raises(OutputError, match="another run is writing"):
        DatasetWriter.open(out, content, resume=True)
    assert (tmp_path / "d.h5.part").stat().st_size == size
    w.close()
    w2 = DatasetWriter.open(out, content, resume=True)
    assert w2.poses_done == 1
    w2.close()


def test_ctrl_c_as_the_dataset_is_finished_leaves_it_whole(tmp_path, monkeypatch):
    """A SIGINT that arrives as the finished file is renamed is held back until the
    rename is done; before the hold it left a ``.part`` without its progress markers,
    which a resume could not continue."""
    import ogm
    from gwsim.dataset import DatasetWriter

    sim, content = _short_run()
    out = tmp_path / "d.h5"
    w = DatasetWriter.open(out, content)
    for i in range(len(sim.poses)):
        r = sim.run_pose(i, 0)
        w.write_pose(i, r.ascan, r.arrivals)
    real_replace = os.replace

    def ctrl_c_then_replace(src, dst):
        os.kill(os.getpid(), signal.SIGINT)
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", ctrl_c_then_replace)
    with pytest.raises(KeyboardInterrupt):
        w.finish()
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.h5"]
    assert len(ogm.read_dataset(out).pose) == len(sim.poses)


def _interrupt(argv: list[str], ready, delay: float) -> tuple[int, str]:
    p = gwogm(*argv, start_new_session=True)
    try:
        _wait_for(lambda: ready() or p.poll() is not None)  # a run that ends is checked below
        time.sleep(delay)
        with contextlib.suppress(ProcessLookupError):  # it may have ended already
            os.killpg(p.pid, signal.SIGINT)  # Ctrl-C: the whole process group
        _, err = p.communicate(timeout=180)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    return p.returncode, err


@pytest.mark.parametrize("delay", [0.0, 0.3, 0.8])
def test_ctrl_c_during_simulate_with_workers(tmp_path, delay):
    out = tmp_path / "d.h5"
    part = tmp_path / "d.h5.part"
    argv = ["simulate", "paper-lab-plate-v1", "-o", str(out), "--workers", "2", "--quiet"]
    rc, err = _interrupt([*argv, *MEDIUM], lambda: _poses_done(part) >= 1, delay)
    left = sorted(p.name for p in tmp_path.iterdir())
    if rc == 0 or left == ["d.h5"]:
        # the run finished before the signal landed (exit 0, nothing on stderr), or the
        # Ctrl-C came as the finished file was committed (exit 130): the file is whole
        import ogm
        import scenarios

        assert (rc, err) in ((0, ""), (130, "gwogm: interrupted\n")), (rc, err)
        assert left == ["d.h5"]
        s = scenarios.load("paper-lab-plate-v1", {"robot.arrangements_deg": [0.0, 90.0]})
        assert len(ogm.read_dataset(out).pose) == len(scenarios.robot_poses(s.robot))
        return
    assert rc == 130, err
    assert err == "gwogm: interrupted\n", err
    assert left == ["d.h5.part"]
    if delay == 0.0:  # the state left is resumable
        p = gwogm(*argv, "--resume", *MEDIUM)
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
        assert sorted(x.name for x in tmp_path.iterdir()) == ["d.h5"]


@pytest.mark.parametrize("delay", [0.0, 0.5, 1.5])
def test_ctrl_c_during_map_leaves_nothing(work, delay):
    before = snapshot(work)
    argv = ["map", str(work / "d.h5"), "-o", str(work / "new.h5"), "--png", str(work / "n.png")]
    # the command runs once its outputs are staged (a .gwogm-* folder appears)
    rc, err = _interrupt(argv, lambda: any(work.glob(".gwogm-*")), delay)
    if rc != 0:  # else the map finished before the signal landed: its outputs are whole
        assert rc == 130, err
        assert err == "gwogm: interrupted\n", err
    after = snapshot(work)
    if rc == 0 or after != before:  # or the Ctrl-C came as the outputs were committed
        import ogm

        assert sorted(set(after) - set(before)) == ["n.png", "new.h5"]
        assert {k: after[k] for k in before} == before
        assert ogm.read_map(work / "new.h5").log_odds.size > 0
        return
    assert after == before
