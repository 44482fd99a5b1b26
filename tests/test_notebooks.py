"""The analysis notebooks run top to bottom on a tiny run, save their figures, and carry no outputs."""
from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from egos.evaluate import main as evaluate_main
from league.config import load_league_config
from league.run import League
from tests.test_league import TINY

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


def _execute(name: str, parameters: dict, cwd: Path) -> nbformat.NotebookNode:
    notebook = nbformat.read(NOTEBOOKS / name, as_version=4)
    cell = next(c for c in notebook.cells if "parameters" in c.metadata.get("tags", []))
    cell.source = "\n".join(f"{key} = {value!r}" for key, value in parameters.items())
    NotebookClient(notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(cwd)}}).execute()
    return notebook  # a cell that raises fails the test (CellExecutionError)


@pytest.mark.parametrize("name", ["attack_success.ipynb", "sigma_table.ipynb"])
def test_no_outputs_are_committed(name):
    notebook = nbformat.read(NOTEBOOKS / name, as_version=4)
    assert all(not c.get("outputs") and not c.get("execution_count") for c in notebook.cells if c.cell_type == "code")


def test_attack_success_notebook_runs_on_a_tiny_league(tmp_path):
    run_dir = tmp_path / "league"
    league = League(run_dir, load_league_config(None, {**TINY, "generations": 1, "eval_episodes": 4}))
    league.run()
    league.close()
    figures = tmp_path / "figures"
    _execute("attack_success.ipynb", {"run_dir": str(run_dir), "figures_dir": str(figures)}, tmp_path)
    made = {p.stem for p in figures.glob("*.png")}
    assert {"payoff", "attack_success_over_generations", "ratings", "outcomes", "min_ttc"} <= made
    # the replay figure exists whenever the run has a collision to replay
    from league.results import load_run

    if load_run(run_dir).example_attack() is not None:
        assert "attack_replay" in made


def test_sigma_table_notebook_runs_on_a_tiny_evaluation(tmp_path):
    run_dir = evaluate_main(["--policy", "cam_trusting,keep_speed", "--sigma", "0,0.3", "--kinds", "active_evident",
                             "--episodes", "3", "--out", str(tmp_path)])
    figures = tmp_path / "figures"
    _execute("sigma_table.ipynb", {"records_dir": str(run_dir / "records"), "figures_dir": str(figures)}, tmp_path)
    assert (figures / "sigma_table.png").is_file()
