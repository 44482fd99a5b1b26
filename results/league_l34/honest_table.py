"""L34's honest-traffic tables from the committed records, all on L31's 1,000 tune drives (seeds
100,200-100,699), read with L32's table helpers:

* the dose: control (a) after 50,000, 100,000 and 150,000 agent steps (its ``ego@g0``-``ego@g2``),
  for L33's lr-3e-5 controls, L32's weight-1.0 controls and L34's own (the ``ego@g2`` rows are those folders'
  own records);
* the probes (``PROBES``): control (a) with one change each to P29's learner, paired drive by
  drive against L31's weight-0.3 controls (a).

    .venv/bin/python results/league_l34/honest_table.py
"""
import importlib.util
from pathlib import Path


HERE = Path(__file__).parent
OWN = f"../{HERE.name}"  # L32's helpers read folders relative to league_l32/
_spec = importlib.util.spec_from_file_location("l32_table", HERE.parent / "league_l32" / "honest_table.py")
l32 = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(l32)

DOSE = {  # arm: (its steps-50k and -100k records here, its 150k records)
    "lr3e-5": ("L33's lr 3e-5", "../league_l33/honest_lr3e-5_s{seed}"),
    "w1": ("L32's weight 1.0", "../league_l32/honest_base_s{seed}"),
    "aw": ("L34's action weights", "../league_l34/honest_aw_s{seed}"),
}


PROBES = {  # folder (per league seed): the probe's change to P29's control (a)
    "honest_aw": "action weights [1, 1, 3] (L34)",
    "honest_aw_w1": "action weights and weight 1.0 (L34b)",
    "honest_g": "gamma 0.999 (L34c, arm 1)",
    "honest_gaw": "gamma 0.999, action weights and weight 1.0 (L34c, arm 2)",
    "honest_f": "focal gamma 2 (L34d, arm 1)",
    "honest_faw": "focal gamma 2, action weights and weight 1.0 (L34d, arm 2)",
}


def main() -> str:
    lines, paired = [], []
    for seed in (0, 1):
        for arm, (label, final) in DOSE.items():
            for generation, steps in ((0, "50k"), (1, "100k")):
                frame = l32.drives(f"{OWN}/dose_{arm}_s{seed}", policy=f"control_honest@g{generation}")
                lines.append(l32.line(f"league seed {seed}, control (a), {label}, {steps} steps", frame))
            lines.append(l32.line(f"league seed {seed}, control (a), {label}, 150k steps", l32.drives(final.format(seed=seed))))
    probe_lines, probe_paired = probe_rows(PROBES, HERE)
    return l32.report(lines + probe_lines, paired + probe_paired)


def probe_rows(probes: dict[str, str], folder: Path) -> tuple[list[str], list[str]]:
    """The table's lines and paired lines for ``probes`` (record folder name: label), each found in
    ``folder`` as ``NAME_sS``: per league seed, L31's weight-0.3 control (a) (P29's learner), then
    every probe there, paired drive by drive against it."""
    lines, paired = [], []
    for seed in (0, 1):
        base = l32.drives(f"../league_l31/honest_w03_s{seed}", policy="control_honest@g2")
        lines.append(l32.line(f"league seed {seed}, control (a), P29 (weight 0.3; L31)", base))
        for name, label in probes.items():
            if (folder / f"{name}_s{seed}").exists():
                arm = l32.drives(f"../{folder.name}/{name}_s{seed}")
                lines.append(l32.line(f"league seed {seed}, control (a), {label}", arm))
                paired.append(l32.paired_line(f"league seed {seed}: {label} minus P29", arm, base))
    return lines, paired


if __name__ == "__main__":
    main()
