"""League players: who plays, in which role, with which (immutable) policy.

* A **learner** (``ego``, ``attacker``) is the policy being trained; it exists as weights only
  between phases and is represented in matches by its latest snapshot.
* A **snapshot** (``ego@g1``) is a frozen player pointing at an immutable checkpoint folder in
  the run directory (written once, atomically, never changed).
* A **fixed** member (``scripted:active_evident``, ``scripted:cam_trusting``) is scripted and
  never changes: the adversary kinds that sigma brings on the attacker side, scripted egos on
  the ego side.

The same spec strings name players on the command line (``league pit``): ``scripted:NAME`` or a
checkpoint folder.
"""
from __future__ import annotations

import dataclasses

ROLES = ("ego", "attacker")
SCRIPTED = "scripted:"
HONEST = f"{SCRIPTED}none"  # honest traffic: no adversary, no attacker agent


@dataclasses.dataclass(frozen=True)
class Player:
    name: str
    role: str
    kind: str            # "snapshot" or "fixed"
    spec: str            # "scripted:NAME" or a checkpoint path relative to the run directory
    generation: int = -1  # the generation a snapshot was taken in; -1 for fixed members

    def __post_init__(self) -> None:
        if self.role not in ROLES:
            raise ValueError(f"player {self.name}: role {self.role!r} is not one of {ROLES}")
        if self.kind not in ("snapshot", "fixed"):
            raise ValueError(f"player {self.name}: kind {self.kind!r} is not 'snapshot' or 'fixed'")

    @property
    def fixed(self) -> bool:
        return self.kind == "fixed"


def fixed_members(scripted_egos, scripted_attackers) -> list[Player]:
    return ([Player(f"{SCRIPTED}{name}", "ego", "fixed", f"{SCRIPTED}{name}") for name in scripted_egos]
            + [Player(f"{SCRIPTED}{name}", "attacker", "fixed", f"{SCRIPTED}{name}") for name in scripted_attackers])


def snapshot(role: str, generation: int, checkpoint: str) -> Player:
    return Player(f"{role}@g{generation}", role, "snapshot", checkpoint, generation)


def scripted_name(spec: str) -> str | None:
    """NAME of a ``scripted:NAME`` spec, else None (a checkpoint)."""
    return spec[len(SCRIPTED):] if spec.startswith(SCRIPTED) else None
