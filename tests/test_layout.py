"""The world package imports nothing from the packages built on it."""
from __future__ import annotations

import ast
from pathlib import Path

import arena

UPWARD = {"egos", "adversaries", "league"}


def test_arena_imports_run_one_way():
    for path in Path(arena.__file__).parent.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for name in names:
                assert name.split(".")[0] not in UPWARD, f"{path.name} imports {name}"


def test_scenario_data_is_installed_with_the_package():
    scenario = arena.load_scenario()
    assert scenario.net_file.is_file() and scenario.route_file.is_file()
    assert all(path.is_file() for path in scenario.source_files.values())
