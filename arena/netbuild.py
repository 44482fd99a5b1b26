"""Rebuild (or check) the committed ``.net.xml`` of every scenario with the packaged netconvert.

    python -m arena.netbuild            # rebuild every scenario's net in place
    python -m arena.netbuild --check    # exit 1 if a committed net differs from a fresh build

The nets are committed (so that a run needs no build step) and this module is the one way
they are made. The comparison ignores netconvert's leading comment, which records the date
and the input paths, and compares the rest byte for byte.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from arena.scenario import Scenario, available_scenarios, load_scenario
from arena.sumo import sumo_binary

NETCONVERT_OPTIONS = (
    "--no-turnarounds", "true",
    # keep the node coordinates as written, so the junction centre is (0, 0)
    "--offset.disable-normalization", "true",
    "--no-warnings", "true",
)


def build_net(scenario: Scenario, output: Path) -> None:
    """Run netconvert on the scenario's plain XML sources, writing ``output``."""
    sources = scenario.source_files
    # Relative names, run in the scenario folder: netconvert copies its inputs into the net's
    # header comment, and a committed net should not carry this machine's paths.
    cmd = [
        sumo_binary("netconvert"),
        "--node-files", sources["nodes"].name,
        "--edge-files", sources["edges"].name,
        "--connection-files", sources["connections"].name,
        *NETCONVERT_OPTIONS,
        "--output-file", os.path.relpath(Path(output).resolve(), scenario.directory),
    ]
    result = subprocess.run(cmd, capture_output=True, text=True, cwd=scenario.directory)
    if result.returncode != 0:
        raise RuntimeError(f"netconvert failed for scenario {scenario.name!r}:\n{result.stderr.strip()}")


def net_body(path: Path) -> str:
    """The net file without netconvert's leading comment (date, paths)."""
    text = path.read_text()
    return text[text.index("<net "):]


def check_net(scenario: Scenario) -> bool:
    """True when the committed net equals a fresh build from the sources."""
    with tempfile.TemporaryDirectory() as tmp:
        fresh = Path(tmp) / scenario.net_file.name
        build_net(scenario, fresh)
        return net_body(fresh) == net_body(scenario.net_file)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true", help="only compare committed nets with a fresh build")
    parser.add_argument("scenarios", nargs="*", help="scenario names (default: all)")
    args = parser.parse_args(argv)
    names = args.scenarios or available_scenarios()
    stale = []
    for name in names:
        scenario = load_scenario(name, require_net=args.check)
        if args.check:
            ok = check_net(scenario)
            print(f"{name}: {'matches a rebuild' if ok else 'DIFFERS from a rebuild'}")
            if not ok:
                stale.append(name)
        else:
            build_net(scenario, scenario.net_file)
            print(f"{name}: wrote {scenario.net_file}")
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
