"""Where things live: fullwave beside the simulator, matplotlib only in the plots modules.

Outside truth: the source tree itself (every import statement of every package module)
and ``sys.modules`` of a fresh interpreter.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = (
    "gwcore",
    "scenarios",
    "gwsim",
    "fullwave",
    "ogm",
    "gwslam",
    "eval",
    "explore",
    "gwogm",
)


def _imports(path: Path) -> set[str]:
    """Absolute names of the modules that ``path`` imports (relative ones resolved)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                names.add(".".join([*base, node.module] if node.module else base))
            else:
                names.add(node.module or "")
    return names


def _modules(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def test_matplotlib_is_imported_only_by_the_plots_modules() -> None:
    users = {
        str(p.relative_to(ROOT))
        for pkg in PACKAGES
        for p in _modules(pkg)
        if any(n.split(".")[0] == "matplotlib" for n in _imports(p))
    }
    assert users == {
        "gwsim/plots.py",
        "fullwave/plots.py",
        "ogm/plots.py",
        "eval/plots.py",
        "explore/plots.py",
    }


def test_the_simulator_never_imports_fullwave() -> None:
    for p in _modules("gwsim"):
        assert not any(n.split(".")[0] == "fullwave" for n in _imports(p)), p


def test_importing_gwsim_loads_neither_fullwave_nor_matplotlib() -> None:
    code = (
        "import sys, gwsim, gwsim.simulate, gwsim.executors, gwsim.sweep\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('fullwave', 'matplotlib'))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == ""


def test_no_import_circle_between_simulate_and_executors() -> None:
    assert "gwsim.executors" in _imports(ROOT / "gwsim" / "simulate.py")
    assert "gwsim.simulate" not in _imports(ROOT / "gwsim" / "executors.py")


#: The import rules of docs/design.md, "Imports": the project packages each may import.
ALLOWED = {
    "gwcore": set(),
    "scenarios": {"gwcore"},
    "gwsim": {"scenarios", "gwcore"},
    "fullwave": {"gwsim", "scenarios", "gwcore"},
    "ogm": {"gwcore"},
    "gwslam": {"ogm", "gwcore"},
    "eval": {"gwslam", "ogm", "gwsim", "scenarios", "gwcore"},
    "explore": {"eval", "ogm", "gwsim", "scenarios", "gwcore"},
    "gwogm": {"gwcore", "scenarios", "gwsim", "fullwave", "ogm", "gwslam", "eval", "explore"},
}


def test_every_package_imports_only_what_design_md_allows() -> None:
    """No import runs back up; ogm never imports the simulator; nothing imports the CLI."""
    for pkg, allowed in ALLOWED.items():
        for p in _modules(pkg):
            used = {n.split(".")[0] for n in _imports(p)} & set(PACKAGES)
            assert used - {pkg} <= allowed, (p, sorted(used - {pkg} - allowed))


def test_importing_ogm_or_gwslam_loads_no_estimation_library() -> None:
    """gtsam and evo are the optional ``[slam]`` extra: ``import ogm`` never touches
    them, and ``import gwslam`` imports gtsam only when a back end runs."""
    code = (
        "import sys, ogm, gwslam, gwslam.pipeline, eval.scores\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('gtsam', 'evo'))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == ""
