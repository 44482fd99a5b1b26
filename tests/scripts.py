"""Scripts that are not modules of the package (``benchmarks/``, ``results/``), loaded by path so
their tests call them as the README's commands run them."""
from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

from arena.records import read_records

ROOT = Path(__file__).resolve().parents[1]


def load_script(path: str | Path) -> ModuleType:
    """The script at ``path`` (absolute, or relative to the repository root) as a fresh module."""
    path = ROOT / path
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def committed_table(script: str) -> tuple[ModuleType, str]:
    """(module, its ``table()`` text) of a results script, after checking that the text is the
    ``table.md`` committed beside the script."""
    module = load_script(script)
    text = module.table()
    assert text == (ROOT / script).with_name("table.md").read_text()
    return module, text


def committed_fresh_table(script: str):
    """(module, its ``table()`` text, its committed records, L45's fresh test seeds) of a script that
    drives L45's fresh episodes (``results/league_l46``, ``results/league_l47``), after checking that
    the text is the ``table.md`` committed beside the script."""
    module, text = committed_table(script)
    fresh = module.l45
    seeds = set(range(fresh.FRESH_OFFSET, fresh.FRESH_OFFSET + fresh.FRESH_EPISODES))
    return module, text, read_records(module.RECORDS), seeds
