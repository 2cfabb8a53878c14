"""The benchmark suite (docs/suite.md): manifests, dataset generation, mappers, scoring.

A suite is a manifest shipped in ``scenarios/suites/NAME.toml``: a generator version and
a list of plate seeds per split. :func:`generate_suite` simulates one dataset per plate
into a folder with an ``index.json``; :func:`run_mapper` maps every dataset with a
mapper (``cone``, ``wall``, ``python:module:function`` or ``cmd:COMMAND``);
:func:`score_suite` scores the map files it finds against the datasets' truth (a plate
without a map is a failure); :func:`write_leaderboard` writes the table (Markdown, JSON,
per-plate CSV) and the box-plot figure.

A failed plate (no map, an unreadable map, a mapper that raised) counts with F1,
precision, recall and every per-feature recall 0, and is counted in ``failures``; its
range sigma is undefined and left out of the median. A map with no occupied cell scores
F1 0 (its precision is undefined and left out of the median).
"""

from __future__ import annotations

import csv
import importlib
import json
import math
import os
import re
import signal
import sys
import time
import tomllib
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from gwcore.atomic import atomic_path
from gwcore.hashing import sha256_file
from scenarios.generate import plate_id

from .errors import EvalInputError

__all__ = [
    "INDEX_NAME",
    "METRICS",
    "FEATURES",
    "Suite",
    "MapperResult",
    "plate_id",
    "suite_names",
    "load_suite",
    "generate_suite",
    "read_index",
    "complete_index",
    "resolve_mapper",
    "run_mapper",
    "score_suite",
    "summarise",
    "suite_scores",
    "write_leaderboard",
]

INDEX_NAME = "index.json"
INDEX_FORMAT = "gwogm.suite-index"
INDEX_VERSION = 1
LEADERBOARD_FORMAT = "gwogm.leaderboard"
#: Headline metrics of the table: (column, JSON path in the scores of one plate).
METRICS = ("f1", "precision", "recall", "range_sigma_mm")
FEATURES = ("outer", "hole", "cut", "weld")
SHIPPED_MAPPERS = ("cone", "wall")


# --- manifests ------------------------------------------------------------------------


@dataclass(frozen=True)
class Suite:
    """A suite manifest: ``id``, ``generator_version``, ``splits`` (name -> seeds)."""

    id: str
    generator_version: int
    splits: dict[str, tuple[int, ...]]
    description: str = ""


def _suites_dir() -> Path:
    return Path(str(resources.files("scenarios") / "suites"))


def suite_names() -> list[str]:
    """Ids of the shipped suites."""
    return sorted(p.stem for p in _suites_dir().glob("*.toml"))


def load_suite(name_or_path: str | os.PathLike[str]) -> Suite:
    """A shipped suite by id, or a manifest file; checked against the generator.

    Raises
    ------
    EvalInputError
        Unknown suite, a malformed manifest, or one made for another generator version.
    """
    from scenarios.generate import GENERATOR_VERSION

    p = Path(name_or_path)
    if not p.is_file():
        p = _suites_dir() / f"{name_or_path}.toml"
    if not p.is_file():
        raise EvalInputError(
            f"{name_or_path}: no suite of this name or file (shipped: {', '.join(suite_names())})"
        )
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
        splits = {str(k): tuple(int(s) for s in v) for k, v in doc["splits"].items()}
        suite = Suite(str(doc["id"]), int(doc["generator_version"]), splits,
                      str(doc.get("description", "")))  # fmt: skip
    except (tomllib.TOMLDecodeError, KeyError, TypeError, ValueError, AttributeError) as e:
        raise EvalInputError(f"{p}: not a suite manifest ({type(e).__name__}: {e})") from None
    if suite.generator_version != GENERATOR_VERSION:
        raise EvalInputError(
            f"{p}: made for generator version {suite.generator_version}; this gwogm has "
            f"version {GENERATOR_VERSION}"
        )
    for split, seeds in splits.items():
        if len(set(seeds)) != len(seeds) or any(s < 0 for s in seeds):
            raise EvalInputError(f"{p}: split {split!r} repeats a seed or has a negative one")
    return suite


def _seeds(suite: Suite, split: str) -> tuple[int, ...]:
    if split not in suite.splits:
        raise EvalInputError(
            f"suite {suite.id} has no split {split!r} (splits: {', '.join(suite.splits)})"
        )
    return suite.splits[split]


# --- generation -----------------------------------------------------------------------


def _ignore_sigint() -> None:
    """Pool workers leave Ctrl-C to the main process, which stops them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _write_text(path: Path, text: str) -> None:
    with atomic_path(path, suffix=".tmp") as tmp:
        Path(tmp).write_text(text, encoding="utf-8")


def _simulate_plate(job: tuple[int, str]) -> dict[str, Any]:
    """Generate plate ``seed`` and simulate it (one process) into ``folder``; its index
    entry. Module level: run in pool workers and on dask.

    A ``.part`` left by a kill is started afresh, not resumed: gwsim's resume gives the
    same content but not the same file bytes, and the index promises the bytes (a plate
    is a minute at most; the lock on the ``.part`` still refuses a concurrent run)."""
    from gwsim import simulate_dataset
    from scenarios.generate import generate

    seed, folder = job
    out = Path(folder)
    plate = generate(seed)
    name = plate.scenario.id
    _write_text(out / f"{name}.toml", plate.toml)
    path = simulate_dataset(
        plate.scenario, out / f"{name}.h5", seed=seed, workers=1, resume=False, progress=False
    )
    return {
        "plate": name,
        "seed": seed,
        "scenario": f"{name}.toml",
        "scenario_sha256": _text_sha(plate.toml),
        "dataset": f"{name}.h5",
        "dataset_sha256": sha256_file(path),
        "features": plate.features,
    }


def _text_sha(text: str) -> str:
    import hashlib

    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def read_index(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """The ``index.json`` of a suite folder.

    Raises
    ------
    EvalInputError
        No index, or not a gwogm suite index.
    """
    p = Path(folder) / INDEX_NAME
    if not p.is_file():
        raise EvalInputError(f"{folder}: no {INDEX_NAME} (run gwogm suite generate first)")
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise EvalInputError(f"{p}: not readable JSON ({e})") from None
    if not isinstance(doc, dict) or doc.get("format") != INDEX_FORMAT:
        raise EvalInputError(f"{p}: not a gwogm suite index")
    return doc


def complete_index(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """:func:`read_index`, refusing a suite whose generation has not finished (a table
    over part of a split would pass for the split)."""
    doc = read_index(folder)
    if not doc.get("complete"):
        raise EvalInputError(
            f"{folder}: {len(doc.get('plates', []))} of {doc.get('n_plates')} plates; "
            f"finish it with gwogm suite generate {doc.get('suite')} --split {doc.get('split')}"
        )
    return doc


def _index_doc(suite: Suite, split: str, entries: dict[int, dict[str, Any]]) -> dict[str, Any]:
    seeds = _seeds(suite, split)
    return {
        "format": INDEX_FORMAT,
        "format_version": INDEX_VERSION,
        "suite": suite.id,
        "split": split,
        "generator_version": suite.generator_version,
        "n_plates": len(seeds),
        "complete": all(s in entries for s in seeds),
        "plates": [entries[s] for s in seeds if s in entries],
    }


def _write_index(folder: Path, doc: dict[str, Any]) -> None:
    _write_text(folder / INDEX_NAME, json.dumps(doc, indent=1, sort_keys=True) + "\n")


def _done_entries(suite: Suite, split: str, folder: Path) -> dict[int, dict[str, Any]]:
    """Entries of an earlier run whose scenario and dataset still match (resume)."""
    from scenarios.generate import generate

    if not (folder / INDEX_NAME).is_file():
        return {}
    doc = read_index(folder)
    if doc.get("suite") != suite.id or doc.get("split") != split:
        raise EvalInputError(
            f"{folder}: holds split {doc.get('split')!r} of suite {doc.get('suite')!r}, "
            f"not {split!r} of {suite.id}; use another folder"
        )
    wanted = set(_seeds(suite, split))
    done: dict[int, dict[str, Any]] = {}
    for e in doc.get("plates", []):
        seed = e.get("seed")
        if seed not in wanted:
            continue
        ds = folder / str(e.get("dataset", ""))
        if (
            e.get("scenario_sha256") == _text_sha(generate(seed).toml)
            and ds.is_file()
            and sha256_file(ds) == e.get("dataset_sha256")
        ):
            done[seed] = e
    return done


def _pool_results(
    fn: Callable[[Any], dict[str, Any]], jobs: list[Any], workers: int, method: str
) -> Iterator[dict[str, Any]]:
    """``fn(job)`` for every job on ``workers`` processes, as they complete."""
    if workers <= 1 or len(jobs) <= 1:
        for j in jobs:
            yield fn(j)
        return
    import multiprocessing as mp

    ctx = mp.get_context(method if method in mp.get_all_start_methods() else "spawn")
    pool = ProcessPoolExecutor(min(workers, len(jobs)), mp_context=ctx, initializer=_ignore_sigint)
    try:
        pending: set[Future[dict[str, Any]]] = {pool.submit(fn, j) for j in jobs}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                yield f.result()
    except BaseException:
        # an interrupt or a failed plate: stop the workers now (a half-written dataset
        # stays as a .part, redone by the next run) rather than wait for their plates
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def generate_suite(
    name_or_path: str | os.PathLike[str],
    split: str,
    folder: str | os.PathLike[str],
    *,
    workers: int = 1,
    executor: str = "process",
    scheduler: str | None = None,
    progress: bool = True,
) -> Path:
    """Simulate every plate of ``split`` into ``folder`` (one ``.toml`` and one ``.h5``
    per plate) and write ``folder/index.json``; returns the index path.

    Plates already in the index with the same scenario hash and an intact dataset
    (sha256) are skipped, and a plate left half-written by a kill is simulated again,
    so running the command again after an interrupt finishes the work with the same
    bytes as an uninterrupted run. ``workers`` plates
    run at once, each simulated by one process, so the files do not depend on it.
    ``executor="dask"`` sends the plates to a dask cluster (``scheduler``: its address;
    none starts a LocalCluster of ``workers``).
    """
    from tqdm import tqdm

    suite = load_suite(name_or_path)
    seeds = _seeds(suite, split)
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    done = _done_entries(suite, split, out)
    jobs = [(s, str(out)) for s in seeds if s not in done]
    _write_index(out, _index_doc(suite, split, done))
    bar = tqdm(total=len(seeds), initial=len(done), desc=f"{suite.id}/{split}", unit="plate",
               disable=not progress)  # fmt: skip
    try:
        if executor == "dask":
            from gwsim.executors import dask_map

            results: Iterable[dict[str, Any]] = dask_map(
                _simulate_plate, jobs, workers=workers, scheduler=scheduler
            )
        elif executor == "process":
            results = _pool_results(_simulate_plate, jobs, workers, "fork")
        else:
            raise EvalInputError(f"executor must be 'process' or 'dask', got {executor!r}")
        for entry in results:
            done[int(entry["seed"])] = entry
            _write_index(out, _index_doc(suite, split, done))
            bar.update(1)
    finally:
        bar.close()
    return out / INDEX_NAME


# --- mappers --------------------------------------------------------------------------


def _ogm_mapper(model: str) -> Callable[[str, str], Any]:
    def run(dataset_path: str, map_path: str) -> None:
        import ogm

        ogm.map_file(dataset_path, map_path, model=model)

    return run


def _cmd_mapper(template: str) -> Callable[[str, str], Any]:
    def run(dataset_path: str, map_path: str) -> None:
        import shlex
        import subprocess

        argv = [a.format(dataset=dataset_path, map=map_path) for a in shlex.split(template)]
        subprocess.run(argv, check=True, stdin=subprocess.DEVNULL, capture_output=True)

    return run


def resolve_mapper(spec: str) -> tuple[str, Callable[[str, str], Any]]:
    """``(name, f)`` for a mapper spec; ``f(dataset_path, map_path)`` writes a map file.

    ``cone`` and ``wall`` are ogm's inverse sensor models (``ogm.map_file(...,
    model=...)``); ``python:module:function`` imports ``module`` (from ``sys.path`` or
    the current folder) and calls ``function``;
    ``cmd:COMMAND`` runs COMMAND (split as a shell would, no shell) with ``{dataset}`` and
    ``{map}`` replaced by the paths, a non-zero exit being a failure.

    Raises
    ------
    EvalInputError
        An unknown spec, a module that does not import, or no such callable.
    """
    if spec in SHIPPED_MAPPERS:
        return spec, _ogm_mapper(spec)
    if spec.startswith("python:"):
        parts = spec.split(":")
        if len(parts) != 3 or not parts[1] or not parts[2]:
            raise EvalInputError(f"--mapper {spec!r}: use python:module:function")
        _, module, func = parts
        if os.getcwd() not in sys.path and "" not in sys.path:
            sys.path.append(os.getcwd())  # as ``python -m`` finds a module in the cwd
        try:
            mod = importlib.import_module(module)
        except ImportError as e:
            raise EvalInputError(f"--mapper {spec!r}: cannot import {module} ({e})") from None
        f = getattr(mod, func, None)
        if not callable(f):
            raise EvalInputError(f"--mapper {spec!r}: {module} has no callable {func}")
        return re.sub(r"[^A-Za-z0-9_.-]", "_", f"{module}.{func}"), f
    if spec.startswith("cmd:"):
        template = spec[4:]
        if "{dataset}" not in template or "{map}" not in template:
            raise EvalInputError(f"--mapper {spec!r}: the command needs {{dataset}} and {{map}}")
        words = template.split()
        return "cmd-" + re.sub(r"[^A-Za-z0-9_.-]", "_", Path(words[0]).name), _cmd_mapper(template)
    raise EvalInputError(
        f"--mapper {spec!r}: use {', '.join(SHIPPED_MAPPERS)}, python:module:function or "
        "cmd:COMMAND"
    )


def _map_plate(job: tuple[str, str, str]) -> dict[str, Any]:
    """Run mapper ``spec`` on one dataset; never raises (a failure is recorded)."""
    spec, dataset, map_path = job
    t0 = time.perf_counter()
    try:
        _, f = resolve_mapper(spec)
        f(dataset, map_path)
        error = None if Path(map_path).is_file() else "the mapper wrote no map file"
    except Exception as e:  # a user's mapper may raise anything: that plate fails
        error = f"{type(e).__name__}: {' '.join(str(e).split())}"
    return {"map": map_path, "error": error, "seconds": time.perf_counter() - t0}


def run_mapper(
    folder: str | os.PathLike[str],
    spec: str,
    maps: str | os.PathLike[str],
    *,
    workers: int = 1,
    progress: bool = True,
) -> dict[str, dict[str, Any]]:
    """Map every dataset of the suite folder with ``spec`` into ``maps/<plate>.h5``;
    per plate ``{"error": None or a message, "seconds": ...}``."""
    from tqdm import tqdm

    resolve_mapper(spec)  # fail before any work on a bad spec
    index = complete_index(folder)
    out = Path(maps)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [
        (spec, str(Path(folder) / e["dataset"]), str(out / f"{e['plate']}.h5"))
        for e in index["plates"]
    ]
    status: dict[str, dict[str, Any]] = {}
    with tqdm(total=len(jobs), desc=f"map {spec}", unit="plate", disable=not progress) as bar:
        for r in _pool_results(_map_plate, jobs, workers, "spawn"):
            status[Path(r["map"]).stem] = r
            bar.update(1)
    return status


# --- scoring --------------------------------------------------------------------------


@dataclass(frozen=True)
class MapperResult:
    """One mapper's per-plate rows (``plate``, ``status``, metrics, per-feature recall)."""

    mapper: str
    rows: list[dict[str, Any]]


def _num(v: Any) -> float:
    return float(v) if isinstance(v, int | float) and v is not None else float("nan")


def _plate_row(entry: dict[str, Any], scores: dict[str, Any] | None, status: str) -> dict[str, Any]:
    f = entry.get("features", {})
    has = {"outer": True, "hole": bool(f.get("holes")), "cut": bool(f.get("cut")),
           "weld": bool(f.get("welds"))}  # fmt: skip
    row: dict[str, Any] = {"plate": entry["plate"], "seed": entry["seed"], "status": status}
    if scores is None:  # a failure: every recall 0 where the plate has the feature
        row.update({"f1": 0.0, "precision": 0.0, "recall": 0.0, "range_sigma_mm": math.nan})
        for k in FEATURES:
            row[f"recall_{k}"] = 0.0 if has[k] else math.nan
    else:
        mp = scores["map"]
        row.update({k: _num(mp.get(k)) for k in ("f1", "precision", "recall")})
        if math.isnan(row["f1"]) and row["recall"] == 0.0:
            row["f1"] = 0.0  # no occupied cell: precision is undefined, nothing was found
        row["range_sigma_mm"] = _num(scores["range"].get("sigma_mm"))
        for k in FEATURES:
            row[f"recall_{k}"] = _num(mp.get("per_feature", {}).get(k)) if has[k] else math.nan
    for k in ("outline", "path", "n_poses"):
        row[k] = f.get(k)
    row["holes"] = len(f.get("holes", []))
    row["welds"] = f.get("welds")
    return row


def score_suite(
    folder: str | os.PathLike[str],
    maps: str | os.PathLike[str],
    *,
    mapper: str | None = None,
    errors: dict[str, dict[str, Any]] | None = None,
) -> MapperResult:
    """Score ``maps/<plate>.h5`` for every plate of the suite folder (scores of
    :func:`eval.scores.score_file` against the plate's dataset, sha256 checked); a plate
    with no map, an unreadable one, or an entry in ``errors`` is a failure."""
    from .scores import score_file

    index = complete_index(folder)
    rows = []
    for e in index["plates"]:
        map_path = Path(maps) / f"{e['plate']}.h5"
        err = (errors or {}).get(e["plate"], {}).get("error")
        if err:
            rows.append(_plate_row(e, None, f"failed: {err}"))
        elif not map_path.is_file():
            rows.append(_plate_row(e, None, "failed: no map"))
        else:
            try:
                sc = score_file(map_path, dataset=Path(folder) / e["dataset"]).scores
                rows.append(_plate_row(e, sc, "ok"))
            except Exception as ex:  # a bad map file fails that plate, not the suite
                rows.append(_plate_row(e, None, f"failed: {type(ex).__name__}: {ex}"))
    return MapperResult(mapper or Path(maps).name, rows)


def _stats(values: Iterable[float]) -> dict[str, float | int]:
    v = np.asarray([x for x in values if x is not None and not math.isnan(x)], dtype=float)
    if not v.size:
        return {"median": math.nan, "q25": math.nan, "q75": math.nan, "iqr": math.nan, "n": 0}
    q25, med, q75 = (float(x) for x in np.percentile(v, [25, 50, 75]))
    return {"median": med, "q25": q25, "q75": q75, "iqr": q75 - q25, "n": int(v.size)}


def summarise(result: MapperResult) -> dict[str, Any]:
    """Median and IQR of every metric and per-feature recall over the plates; failures."""
    rows = result.rows
    out: dict[str, Any] = {
        "mapper": result.mapper,
        "plates": len(rows),
        "failures": sum(r["status"] != "ok" for r in rows),
    }
    for k in METRICS:
        out[k] = _stats(r[k] for r in rows)
    out["per_feature_recall"] = {k: _stats(r[f"recall_{k}"] for r in rows) for k in FEATURES}
    return out


def suite_scores(summary: dict[str, Any], title: str) -> dict[str, Any]:
    """One mapper's medians in the layout of a scores JSON (``map.f1``, ``map.precision``,
    ``map.recall``, ``map.per_feature.<kind>``, ``range.sigma_mm``), so that ``gwogm
    baseline write`` makes a baseline of them and the ``--baseline`` gate checks them."""
    return {
        "map": {
            **{k: summary[k]["median"] for k in ("f1", "precision", "recall")},
            "per_feature": {k: v["median"] for k, v in summary["per_feature_recall"].items()},
        },
        "range": {"sigma_mm": summary["range_sigma_mm"]["median"]},
        "inputs": {
            "scenario_id": title,
            "mapper": summary["mapper"],
            "plates": summary["plates"],
            "failures": summary["failures"],
        },
    }


# --- leaderboard ----------------------------------------------------------------------


def _jsonable(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_jsonable(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _fmt(s: dict[str, Any], digits: int = 3) -> str:
    if not s["n"]:
        return "-"
    return f"{s['median']:.{digits}f} ({s['iqr']:.{digits}f})"


def _markdown(summaries: list[dict[str, Any]], title: str) -> str:
    head = ["mapper", "plates", "failures", "F1", "precision", "recall", "range sigma mm",
            *(f"recall {k}" for k in FEATURES)]  # fmt: skip
    lines = [f"# {title}", "", "Median (inter-quartile range) over the plates; a failed "
             "plate counts 0 in F1, precision and recall.", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]  # fmt: skip
    for s in summaries:
        cells = [s["mapper"], str(s["plates"]), str(s["failures"]), _fmt(s["f1"]),
                 _fmt(s["precision"]), _fmt(s["recall"]), _fmt(s["range_sigma_mm"], 2),
                 *(_fmt(s["per_feature_recall"][k]) for k in FEATURES)]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _previous(json_path: Path, keep: set[str], title: str) -> list[MapperResult]:
    """Other mappers' results already in the leaderboard of the same suite and split
    (``title``): the table grows mapper by mapper."""
    if not json_path.is_file():
        return []
    try:
        doc = json.loads(json_path.read_text(encoding="utf-8"))
        if doc.get("format") != LEADERBOARD_FORMAT or doc.get("title") != title:
            return []
        return [
            MapperResult(
                m, [{k: (math.nan if v is None else v) for k, v in r.items()} for r in rows]
            )
            for m, rows in doc["plates"].items()
            if m not in keep
        ]
    except (OSError, ValueError, KeyError, AttributeError):
        return []


def write_leaderboard(
    results: list[MapperResult],
    out: str | os.PathLike[str],
    *,
    title: str = "gwogm suite leaderboard",
) -> dict[str, Path]:
    """Write ``leaderboard.md``, ``leaderboard.json``, ``plates.csv``, ``leaderboard.png``
    and, per mapper of ``results``, ``scores-<mapper>.json`` (:func:`suite_scores`) into
    ``out`` (each atomically); mappers already in
    ``out/leaderboard.json`` under the same ``title`` and not in ``results`` are kept (the
    table grows mapper by mapper)."""
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    files = {"md": folder / "leaderboard.md", "json": folder / "leaderboard.json",
             "csv": folder / "plates.csv", "png": folder / "leaderboard.png"}  # fmt: skip
    target: dict[str, Path] = dict(files)
    allres = _previous(files["json"], {r.mapper for r in results}, title) + list(results)
    allres.sort(key=lambda r: r.mapper)
    summaries = [summarise(r) for r in allres]
    summary_of = {r.mapper: s for r, s in zip(allres, summaries, strict=True)}
    doc = {"format": LEADERBOARD_FORMAT, "title": title, "mappers": summaries,
           "plates": {r.mapper: r.rows for r in allres}}  # fmt: skip
    _write_text(target["json"], json.dumps(_jsonable(doc), indent=1) + "\n")
    _write_text(target["md"], _markdown(summaries, title))
    keys = ["mapper", *allres[0].rows[0].keys()] if allres and allres[0].rows else ["mapper"]
    with (
        atomic_path(target["csv"], suffix=".tmp") as tmp,
        open(tmp, "w", newline="", encoding="utf-8") as fh,
    ):
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in allres:
            for row in r.rows:
                w.writerow({"mapper": r.mapper, **_jsonable(row)})
    with atomic_path(target["png"], suffix=".png") as tmp:
        from .plots import suite_boxplots

        suite_boxplots([(r.mapper, r.rows) for r in allres], tmp)
    for r in results:  # the gate's input, one per mapper of this call
        path = folder / f"scores-{r.mapper}.json"
        scores = _jsonable(suite_scores(summary_of[r.mapper], title))
        _write_text(path, json.dumps(scores, indent=1) + "\n")
        target[f"scores-{r.mapper}"] = path
    return target
