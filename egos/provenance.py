"""Where a result was computed: software versions, the host, and the code's git state.

Written into every checkpoint's ``meta.json`` (``egos.checkpoint``) and next to every committed
league phase (``league.store``), like stable-baselines3's ``system_info.txt``. The same config
and seeds give the same weights bit for bit on one host and one software stack; across hosts
they need not (L47's remake of a league seed matched its original's first ego snapshot and not
its first attacker, and nothing on record said on what kind of machine the original had run).
So the record names what can change floating-point results without any change of code:

* ``versions``: python and the packages that compute (torch, numpy, SUMO, SB3, Ray, ...);
* ``host``: the CPU model, the vector instruction set torch dispatches to (``isa``: e.g.
  ``AVX512`` or ``AVX2``; its kernels round differently), logical CPUs, torch's thread count
  and the platform;
* ``git_revision`` and ``git_dirty``: the commit of the code that ran, and whether tracked
  files differed from it.

No host name or user name is recorded: the record describes a machine's kind, not who ran it.
"""
from __future__ import annotations

import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path

PACKAGES = ("arena-av", "torch", "numpy", "stable-baselines3", "gymnasium", "pettingzoo", "libsumo", "eclipse-sumo",
            "ray", "safetensors")


def versions() -> dict[str, str]:
    """Python's version and each of :data:`PACKAGES`' installed version ("not installed")."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``; the platform's processor string elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def host() -> dict:
    """The machine's kind, as far as it can change floating-point results (module docstring)."""
    import torch

    return {"cpu": cpu_model(), "isa": torch.backends.cpu.get_cpu_capability(), "cpus": os.cpu_count(),
            "torch_threads": torch.get_num_threads(), "platform": platform.platform()}


def _git(*args: str) -> subprocess.CompletedProcess | None:
    try:
        return subprocess.run(["git", *args], capture_output=True, text=True, timeout=5,
                              cwd=Path(__file__).resolve().parent)
    except (OSError, subprocess.TimeoutExpired):
        return None


def git_state() -> dict:
    """``git_revision`` (the commit of this code, "unknown" outside a clone) and ``git_dirty``
    (tracked files differ from it; None when unknown)."""
    head = _git("rev-parse", "HEAD")
    revision = head.stdout.strip() if head is not None and head.returncode == 0 else ""
    if not revision:
        return {"git_revision": "unknown", "git_dirty": None}
    status = _git("status", "--porcelain", "--untracked-files=no")
    return {"git_revision": revision, "git_dirty": None if status is None else bool(status.stdout.strip())}


def provenance() -> dict:
    """``versions``, ``host``, ``git_revision`` and ``git_dirty`` together."""
    return {"versions": versions(), "host": host(), **git_state()}


def host_line(record: dict) -> str:
    """One short line naming a record's host and stack, for status tables and warnings."""
    h, v = record.get("host", {}), record.get("versions", {})
    return f"{h.get('cpu', '?')} ({h.get('isa', '?')}, {h.get('cpus', '?')} CPUs), torch {v.get('torch', '?')}"


def differences(old: dict, new: dict) -> list[str]:
    """What differs between two records that can change results ("host isa: AVX2 -> AVX512", ...);
    the thread count and the platform string are left out (the league pins torch's threads, and
    a kernel update does not change arithmetic)."""
    out = []
    for section, keys in (("host", ("cpu", "isa")), ("versions", None)):
        a, b = old.get(section, {}), new.get(section, {})
        for key in keys or sorted(set(a) | set(b)):
            if a.get(key) != b.get(key):
                out.append(f"{section} {key}: {a.get(key, 'unrecorded')} -> {b.get(key, 'unrecorded')}")
    if old.get("git_revision") != new.get("git_revision"):
        out.append(f"git revision: {old.get('git_revision', 'unrecorded')} -> {new.get('git_revision')}")
    return out


def changes_since(old: dict) -> str:
    """What differs between ``old`` and this process's record, on one line ("" when nothing does);
    where the instruction set differs, how to make torch dispatch as it did there (its dispatch
    changed P33's attacker phase, ``results/league_l47``)."""
    changed = differences(old, provenance())
    if not changed:
        return ""
    isa = old.get("host", {}).get("isa")
    hint = (f" (ATEN_CPU_CAPABILITY={isa.lower()} makes torch dispatch as it did there, on a CPU that has that "
            "instruction set)" if isa and any(c.startswith("host isa") for c in changed) else "")
    return "; ".join(changed) + hint
