"""One-command runs: simulate, map, score, plot and report into one folder.

``run("paper-lab-plate-v1", "runs/lab")`` writes::

    runs/lab/data.h5          dataset (gwsim.simulate_dataset)
    runs/lab/map.h5, map.png  map (ogm.map_file)
    runs/lab/scores.json      scores (eval.scores)
    runs/lab/*.png            map with truth, range-error histogram, per-arrangement bars
    runs/lab/report.md        the report embedding them
"""

from __future__ import annotations

import os
import shlex
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .scores import Scored, score_file, write_json

__all__ = ["RunResult", "run"]


@dataclass(frozen=True)
class RunResult:
    """Scores of a run and the files it wrote (name -> path)."""

    scored: Scored
    files: dict[str, Path]

    @property
    def scores(self) -> dict[str, Any]:
        return self.scored.scores


def run(
    scenario: str | os.PathLike[str],
    outdir: str | os.PathLike[str],
    *,
    seed: int = 0,
    overrides: Mapping[str, Any] | None = None,
    workers: int | None = None,
    progress: bool = True,
    plots: bool = True,
    report: bool = True,
    model: str | None = None,
) -> RunResult:
    """Simulate ``scenario`` (id or TOML path, with dotted ``overrides``), map, score,
    and write plots and a report into ``outdir``.

    Parameters
    ----------
    scenario : built-in id or path of a scenario TOML
    outdir : folder, created if needed; files in it are replaced
    seed : base seed of the simulation
    overrides : ``{"noise.snr_db": 30, ...}`` as ``--set`` gives
    workers : simulation processes (None = all cores); results do not depend on it
    progress : show the simulator's progress bar
    plots, report : write the PNGs and ``report.md``
    model : the mapper's inverse sensor model, "wall" (default) or "cone" (the paper's)
    """
    import gwsim
    import ogm
    import scenarios

    s = scenarios.load(str(scenario), dict(overrides or {}))
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {"data": out / "data.h5", "map": out / "map.h5"}
    files["data"].unlink(missing_ok=True)
    gwsim.simulate_dataset(s, files["data"], seed=seed, workers=workers, progress=progress)
    files["map_png"] = out / "map.png"
    omap = ogm.map_file(
        files["data"], files["map"], png=files["map_png"] if plots else None, model=model
    )
    if not plots:
        files.pop("map_png")
    from ogm.wall_files import write_walls_geojson

    if omap.walls is not None:  # the walls just written into the map file
        files["walls"] = out / "walls.geojson"
        write_walls_geojson(omap.walls, files["walls"])
    scored = score_file(files["map"])
    scored.scores["inputs"]["overrides"] = {k: v for k, v in (overrides or {}).items()}
    files["scores"] = write_json(scored.scores, out / "scores.json")
    if plots:
        from .plots import write_plots

        ds = ogm.read_dataset(files["data"])
        files.update(write_plots(scored, out, poses=ds.pose))
    if report:
        from .report import write_report

        cmd = ["gwogm", "run", str(scenario), "-o", str(outdir), "--seed", str(seed)]
        for k, v in (overrides or {}).items():
            cmd += ["--set", f"{k}={v}"]
        names = {"map": "map_truth", "histogram": "histogram", "arrangements": "arrangements"}
        names["map_png"] = "map_png"
        images = {k: files[v] for k, v in names.items() if v in files}
        files["report"] = write_report(
            scored.scores,
            out / "report.md",
            images=images,
            extra_inputs={"command": shlex.join(cmd)},
        )
    return RunResult(scored=scored, files=files)
