"""L37's gate from the committed records: control (a) of each P32 arm on L31's 1,000 honest tune
drives (seeds 100,200-100,699), paired drive by drive against L31's weight-0.3 controls (a) (P29's
learner), with L34's probe table (``results/league_l34/honest_table.py``).

    .venv/bin/python results/league_l37/honest_table.py
"""
import importlib.util
from pathlib import Path


HERE = Path(__file__).parent
_spec = importlib.util.spec_from_file_location("l34_table", HERE.parent / "league_l34" / "honest_table.py")
l34 = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(l34)

ARMS = {  # folder (per league seed): the arm's change to P29's control (a)
    "honest_p32a_focal2_aw_w03": "P32a: action weights [1, 1, 3] and focal gamma 2 at weight 0.3",
    "honest_p32b_focal2_aw_w06": "P32b: the same at weight 0.6",
}


def main() -> str:
    return l34.l32.report(*l34.probe_rows(ARMS, HERE))


if __name__ == "__main__":
    main()
