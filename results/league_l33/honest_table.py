"""L33's honest-traffic table from the committed records: per league seed, control (a) at lr 3e-5
against L31's control (a) at P29's lr 1e-4 (weight 0.3) on the same 1,000 tune drives (seeds
100,200-100,699), paired drive by drive. Reads the records as L32's table does (its helpers).

    .venv/bin/python results/league_l33/honest_table.py
"""
import importlib.util
from pathlib import Path


HERE = Path(__file__).parent
_spec = importlib.util.spec_from_file_location("l32_table", HERE.parent / "league_l32" / "honest_table.py")
l32 = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(l32)


def main() -> str:
    lines, paired = [], []
    for seed in (0, 1):
        base = l32.drives(f"../league_l31/honest_w03_s{seed}", policy="control_honest@g2")
        arm = l32.drives(f"../league_l33/honest_lr3e-5_s{seed}")
        lines += [l32.line(f"league seed {seed}, control (a), lr 1e-4 (P29; L31)", base),
                  l32.line(f"league seed {seed}, control (a), lr 3e-5", arm)]
        paired.append(l32.paired_line(f"league seed {seed}: lr 3e-5 minus lr 1e-4", arm, base))
    return l32.report(lines, paired)


if __name__ == "__main__":
    main()
