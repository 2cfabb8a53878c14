"""``gwogm map --extent``: the grid is the box asked for, and a bad box is one error line."""

from __future__ import annotations

from pathlib import Path

import pytest

import ogm
import scenarios
from gwogm.cli import main
from gwsim.simulate import simulate_dataset


@pytest.fixture(scope="module")
def lab(tmp_path_factory: pytest.TempPathFactory) -> Path:
    s = scenarios.load("paper-lab-plate-v1", {"robot.step": 0.1})
    out = tmp_path_factory.mktemp("extent") / "lab.h5"
    return simulate_dataset(s, out, workers=1, progress=False)


@pytest.mark.parametrize(
    ("box", "shape", "origin"),
    [("0,0,2,1", (1000, 2000), (0.0, 0.0)), ("-0.1,0.2,0.5,0.9", (700, 600), (-0.1, 0.2))],
)
def test_extent_option_sets_the_grid(
    lab: Path, tmp_path: Path, box: str, shape: tuple[int, int], origin: tuple[float, float]
) -> None:
    out = tmp_path / "m.h5"
    assert main(["map", str(lab), "-o", str(out), f"--extent={box}"]) == 0  # "=": X0 < 0
    m = ogm.read_map(out)
    assert m.grid.shape == shape
    assert tuple(m.grid.origin) == pytest.approx(origin, abs=1e-12)


@pytest.mark.parametrize("box", ["0,0,-2,1", "0,0,2", "0,0,2,nan", "a,b,c,d"])
def test_bad_extent_is_one_line_and_exit_2(
    lab: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], box: str
) -> None:
    out = tmp_path / "m.h5"
    assert main(["map", str(lab), "-o", str(out), "--extent", box]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--extent" in err[0], err
    assert not out.exists()


def test_model_option_picks_the_inverse_model_and_labels_round_trip(
    lab: Path, tmp_path: Path
) -> None:
    """``--model cone`` is the paper's Algorithm 2 (its echoes as before: no two-sided
    echoes), the default is the wall model; both write the echo labels, which read back."""
    maps = {}
    for model in ("cone", None):
        out = tmp_path / f"{model}.h5"
        argv = ["map", str(lab), "-o", str(out)] + ([] if model is None else ["--model", model])
        assert main(argv) == 0
        maps[model] = ogm.read_map(out)
    assert maps["cone"].params["model"] == "cone" and maps["cone"].params["two_sided"] is False
    assert maps[None].params["model"] == "wall" and maps[None].params["two_sided"] is True
    for m in maps.values():
        assert m.echoes.label.dtype.kind == "i" and set(m.echoes.label.tolist()) <= set(range(6))
    # truth-free extents: the cone's holds every echo's on-axis point (ghosts included),
    # the wall model's its walls
    assert maps["cone"].log_odds.size > maps[None].log_odds.size


def test_bad_model_is_one_line_and_exit_2(
    lab: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "m.h5"
    assert main(["map", str(lab), "-o", str(out), "--model", "arc"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--model" in err[0], err
    assert not out.exists()
