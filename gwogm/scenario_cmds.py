"""``gwogm scenarios`` and ``gwogm scenario show|export``.

Every error is a :class:`~scenarios.errors.ScenarioError`, which the dispatcher in
``gwogm`` prints as one line with exit code 2; ``export`` writes no file on error.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from gwcore.outputs import OutputSet

__all__ = ["register", "add_set_option", "overrides_from", "scenario_inputs"]


def add_set_option(p: argparse.ArgumentParser) -> None:
    """The ``--set key=value`` option shared by every command that takes a scenario."""
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario key, e.g. --set noise.snr_db=30 (repeatable)",
    )


def overrides_from(args: argparse.Namespace) -> dict[str, object]:
    from scenarios import parse_override

    return dict(parse_override(t) for t in args.overrides)


def scenario_inputs(scenario: str) -> list[Path]:
    """The files a scenario argument reads: the TOML file when it names one (a built-in
    id reads none the user owns). Outputs must not resolve to these."""
    p = Path(scenario)
    return [p] if p.is_file() else []


def _list(args: argparse.Namespace) -> int:
    import scenarios

    rows = scenarios.list_builtins()
    width = max(len(i) for i, _ in rows)
    for sid, title in rows:
        print(f"{sid:<{width}}  {title}")
    return 0


def _show(args: argparse.Namespace) -> int:
    import scenarios

    s = scenarios.load(args.scenario, overrides_from(args))
    print(scenarios.to_toml(s), end="")
    return 0


def _export(args: argparse.Namespace) -> int:
    import scenarios
    from scenarios import outline_io
    from scenarios.errors import ScenarioError

    targets = [(opt, f) for opt, f in (("--dxf", args.dxf), ("--stl", args.stl)) if f]
    if not targets:
        raise ScenarioError(
            args.scenario, "", "nothing to export; give --dxf FILE and/or --stl FILE"
        )
    # Every output checked and staged before the scenario is even loaded; the files
    # appear together, only when both were written.
    with OutputSet(inputs=scenario_inputs(args.scenario)) as out:
        staged = [(opt, path, out.file(path, opt)) for opt, path in targets]
        s = scenarios.load(args.scenario, overrides_from(args))
        data = {
            "--dxf": lambda: outline_io.dxf_text(s).encode("utf-8"),
            "--stl": lambda: outline_io.stl_bytes(s),
        }
        for opt, _, tmp in staged:
            outline_io.atomic_write(tmp, data[opt]())
    for _, path, _ in staged:
        print(f"wrote {path}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scenarios", help="list built-in scenario ids")
    p.set_defaults(func=_list)
    sc = sub.add_parser("scenario", help="show or export a scenario")
    scs = sc.add_subparsers(dest="scenario_command", metavar="ACTION")
    scs.required = True
    show = scs.add_parser("show", help="print the resolved scenario TOML")
    show.add_argument("scenario", metavar="ID_OR_PATH")
    add_set_option(show)
    show.set_defaults(func=_show)
    exp = scs.add_parser(
        "export", help="write the plate outline as DXF and the extruded plate as STL"
    )
    exp.add_argument("scenario", metavar="ID_OR_PATH")
    exp.add_argument("--dxf", metavar="FILE", help="plate outline and holes, metres")
    exp.add_argument("--stl", metavar="FILE", help="plate extruded to its thickness, metres")
    add_set_option(exp)
    exp.set_defaults(func=_export)
