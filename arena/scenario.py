"""Scenarios: the intersection geometry and demand that an episode runs on.

A scenario is data in ``sumo_nets/<name>/`` (see that package's docstring). This module
reads its ``scenario.json`` into a frozen :class:`Scenario` and derives what the env needs
from the route file: every movement (``FROM_TO`` route ids) and its turn kind. Loading checks
that the files exist, so a typo in a scenario name fails here with the list of known names
rather than deep inside SUMO.
"""
from __future__ import annotations

import dataclasses
import importlib.resources
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

DEFAULT_SCENARIO = "cross_priority"


@dataclasses.dataclass(frozen=True)
class Demand:
    """Honest traffic drawn per episode.

    vehicles_per_episode: inclusive range [lo, hi] of non-ego vehicles per episode.
    depart_window_s: honest departures are spread uniformly over this window [s].
    """

    vehicles_per_episode: tuple[int, int]
    depart_window_s: float


@dataclasses.dataclass(frozen=True)
class Movement:
    """One way through the junction: the route id, its arms and its turn kind."""

    route_id: str
    from_arm: str
    to_arm: str
    turn: str  # "left", "straight" or "right"
    in_edge: str
    out_edge: str


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A scenario's description plus the absolute paths of its files."""

    name: str
    description: str
    directory: Path
    net_file: Path
    route_file: Path
    source_files: dict
    junction_id: str
    centre_xy: tuple[float, float]
    lanes_per_direction: int
    approach_length_m: float
    speed_limit_mps: float
    zone_radius_m: float
    arms: tuple[str, ...]
    demand: Demand
    movements: tuple[Movement, ...]

    def movements_from(self, arm: str) -> tuple[Movement, ...]:
        return tuple(m for m in self.movements if m.from_arm == arm)

    def turn_of(self, route_id: str) -> str:
        """"left", "straight" or "right" for a route id."""
        return next(m.turn for m in self.movements if m.route_id == route_id)


def scenarios_root() -> Path:
    """The installed ``sumo_nets`` folder."""
    return Path(str(importlib.resources.files("sumo_nets")))


def available_scenarios() -> list[str]:
    root = scenarios_root()
    return sorted(p.parent.name for p in root.glob("*/scenario.json"))


def _turn_kind(from_xy: tuple[float, float], to_xy: tuple[float, float]) -> str:
    """Turn kind from the arm end points, for right-hand traffic around a centre at (0, 0)."""
    heading_in = (-from_xy[0], -from_xy[1])
    cross = heading_in[0] * to_xy[1] - heading_in[1] * to_xy[0]
    if math.isclose(cross, 0.0, abs_tol=1e-9):
        return "straight"
    return "left" if cross > 0 else "right"


def load_scenario(name_or_dir: str | Path = DEFAULT_SCENARIO, *, require_net: bool = True) -> Scenario:
    """Load a scenario by name (a folder of ``sumo_nets``) or by the path of a folder.

    ``require_net=False`` is for the net builder, which loads a scenario before its net exists.

    Raises ``ValueError`` for an unknown name (listing the known ones) and
    ``FileNotFoundError`` naming the missing file when the folder is incomplete.
    """
    candidate = Path(name_or_dir)
    if candidate.is_dir():
        directory = candidate.resolve()
    else:
        directory = scenarios_root() / str(name_or_dir)
        if not (directory / "scenario.json").is_file():
            raise ValueError(
                f"scenario: unknown scenario {str(name_or_dir)!r}; known scenarios: "
                f"{', '.join(available_scenarios())} (or pass the path of a scenario folder)"
            )
    description_file = directory / "scenario.json"
    if not description_file.is_file():
        raise FileNotFoundError(f"scenario: {description_file} does not exist")
    raw = json.loads(description_file.read_text())
    net_file = directory / raw["net_file"]
    route_file = directory / raw["route_file"]
    for path in (net_file, route_file) if require_net else (route_file,):
        if not path.is_file():
            raise FileNotFoundError(
                f"scenario {raw['name']!r}: {path} does not exist (python -m arena.netbuild rebuilds nets)"
            )
    node_xy = _node_positions(directory / raw["sources"]["nodes"])
    movements = _movements(route_file, node_xy)
    demand = raw["demand"]
    return Scenario(
        name=raw["name"],
        description=raw["description"],
        directory=directory,
        net_file=net_file,
        route_file=route_file,
        source_files={k: directory / v for k, v in raw["sources"].items()},
        junction_id=raw["junction_id"],
        centre_xy=node_xy[raw["junction_id"]],
        lanes_per_direction=int(raw["lanes_per_direction"]),
        approach_length_m=float(raw["approach_length_m"]),
        speed_limit_mps=float(raw["speed_limit_mps"]),
        zone_radius_m=float(raw["zone_radius_m"]),
        arms=tuple(raw["arms"]),
        demand=Demand(tuple(int(v) for v in demand["vehicles_per_episode"]), float(demand["depart_window_s"])),
        movements=movements,
    )


def _node_positions(nodes_file: Path) -> dict[str, tuple[float, float]]:
    root = ET.parse(nodes_file).getroot()
    return {n.get("id"): (float(n.get("x")), float(n.get("y"))) for n in root.iter("node")}


def _movements(route_file: Path, node_xy: dict[str, tuple[float, float]]) -> tuple[Movement, ...]:
    root = ET.parse(route_file).getroot()
    movements = []
    for route in root.iter("route"):
        in_edge, out_edge = route.get("edges").split()
        from_arm, to_arm = in_edge.split("_")[0], out_edge.split("_")[0]
        turn = _turn_kind(node_xy[from_arm], node_xy[to_arm])
        movements.append(Movement(route.get("id"), from_arm, to_arm, turn, in_edge, out_edge))
    return tuple(movements)
