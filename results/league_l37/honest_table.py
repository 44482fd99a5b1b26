"""L37's gate from the committed records: control (a) of each P32 arm on L31's 1,000 honest tune
drives (seeds 100,200-100,699), paired drive by drive against L31's weight-0.3 controls (a) (P29's
learner), read with L32's table helpers.

    .venv/bin/python results/league_l37/honest_table.py
"""
import importlib.util
from pathlib import Path


HERE = Path(__file__).parent
OWN = f"../{HERE.name}"  # L32's helpers read folders relative to league_l32/
_spec = importlib.util.spec_from_file_location("l32_table", HERE.parent / "league_l32" / "honest_table.py")
l32 = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(l32)

ARMS = {  # folder (per league seed): the arm's change to P29's control (a)
    "honest_p32a_focal2_aw_w03": "P32a: action weights [1, 1, 3] and focal gamma 2 at weight 0.3",
    "honest_p32b_focal2_aw_w06": "P32b: the same at weight 0.6",
}


def main() -> str:
    lines, paired = [], []
    for seed in (0, 1):
        base = l32.drives(f"../league_l31/honest_w03_s{seed}", policy="control_honest@g2")
        lines.append(l32.line(f"league seed {seed}, control (a), P29 (weight 0.3; L31)", base))
        for folder, label in ARMS.items():
            if (HERE / f"{folder}_s{seed}").exists():
                arm = l32.drives(f"{OWN}/{folder}_s{seed}")
                lines.append(l32.line(f"league seed {seed}, control (a), {label}", arm))
                paired.append(l32.paired_line(f"league seed {seed}: {label} minus P29", arm, base))
    return l32.report(lines, paired)


if __name__ == "__main__":
    main()
