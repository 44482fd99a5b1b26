"""Checkpoints that cannot execute code: safetensors weights plus JSON metadata.

A stable-baselines3 ``.zip`` runs cloudpickle when loaded, so a crafted file executes code.
A checkpoint here is a folder of two files, neither of which can:

* ``weights.safetensors``: the policy's ``state_dict`` (tensors only; safetensors parses a JSON
  header and raw bytes, nothing else);
* ``meta.json``: format version, algorithm, observation layout and size, action count, the
  network architecture (head sizes and the observation encoder as data, ``egos.extractors``),
  the resolved config, where it was made (``egos.provenance``: package versions, the host's CPU
  and instruction set, the git revision), and the SHA-256 of the weights file.

Loading reads the JSON, checks the weights' SHA-256 against it (a truncated or tampered file is
one clear :class:`CheckpointError`), rebuilds the policy from the metadata, loads the tensors
with strict shape checks, and refuses an env whose observation size differs, naming both sizes.
Saving writes into a hidden temporary folder and renames it into place, so a kill during a save
never leaves a half-written checkpoint under the final name.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import uuid
from pathlib import Path

import gymnasium
import numpy as np
import torch as th
from safetensors import SafetensorError
from safetensors.torch import load_model, save_file
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.dqn.policies import DQNPolicy

from egos import inference
from egos.extractors import extractor_kwargs, extractor_meta
from egos.provenance import provenance

FORMAT_VERSION = 1
POLICY_CLASSES = {"ppo": ActorCriticPolicy, "dqn": DQNPolicy}
WEIGHTS, META = "weights.safetensors", "meta.json"


class CheckpointError(ValueError):
    """A checkpoint is missing, damaged, or does not fit the env it is used with."""


def file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def stored_tensors(policy: BasePolicy) -> tuple[dict, dict[str, str]]:
    """The policy's ``state_dict`` as it is stored: each tensor that several modules share (SB3's
    shared features extractor) once, under its first name, and ``{dropped name: kept name}``.
    ``load_model`` restores every dropped name from the module's own sharing."""
    tensors, aliases, first = {}, {}, {}
    for name, tensor in policy.state_dict().items():
        key = (tensor.data_ptr(), tensor.dtype, tuple(tensor.shape), tensor.stride())
        if key in first:
            aliases[name] = first[key]
        else:
            first[key] = name
            tensors[name] = tensor.contiguous()
    return tensors, aliases


def save_checkpoint(policy: BasePolicy, path: str | Path, *, algorithm: str, observation_layout: dict,
                    config: dict, extra: dict | None = None, attach=None) -> Path:
    """Write ``policy`` as a checkpoint folder at ``path`` (atomically; an existing one is replaced).
    ``attach(folder) -> dict``: writes more files into the folder before it is renamed into place,
    and returns their entries for ``meta.json`` (e.g. ``egos.learner.save_demonstrations``)."""
    path = Path(path)
    tmp = path.parent / f".{path.name}.tmp-{uuid.uuid4().hex}"
    tmp.mkdir(parents=True)
    try:
        tensors, aliases = stored_tensors(policy)
        # One metadata entry: safetensors writes its metadata from a hash map whose order changes
        # from process to process, so one entry per alias (save_model's way) made the same
        # weights a different file, and a different weights_sha256, in every run
        save_file(tensors, str(tmp / WEIGHTS), metadata={"aliases": json.dumps(aliases, sort_keys=True)})
        meta = {
            "format_version": FORMAT_VERSION,
            "algorithm": algorithm,
            "observation": {"size": int(policy.observation_space.shape[0]), "layout": observation_layout},
            "action_space": {"type": "Discrete", "n": int(policy.action_space.n)},
            "net_arch": policy.net_arch,
            "features_extractor": extractor_meta(policy),
            "config": config,
            **provenance(),  # versions, host, git_revision, git_dirty
            "weights_sha256": file_sha256(tmp / WEIGHTS),
            **(extra or {}),
        }
        if attach is not None:
            meta.update(attach(tmp))
        (tmp / META).write_text(json.dumps(meta, indent=2, default=str))
        if path.exists():
            old = path.parent / f".{path.name}.old-{uuid.uuid4().hex}"
            os.replace(path, old)
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return path


def checkpoint_name(meta: dict, path: str | Path) -> str:
    """The name a checkpoint's drive records carry: its run folder and step (``meta["name"]``)."""
    return str(meta.get("name", Path(path).name))


def read_meta(path: str | Path) -> dict:
    path = Path(path)
    if not (path / META).is_file() or not (path / WEIGHTS).is_file():
        raise CheckpointError(f"{path}: not a checkpoint (needs {META} and {WEIGHTS})")
    try:
        meta = json.loads((path / META).read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CheckpointError(f"{path / META}: damaged metadata ({exc})") from None
    if meta.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(f"{path}: format version {meta.get('format_version')!r}, this code reads {FORMAT_VERSION}")
    return meta


def observation_env(meta: dict) -> dict:
    """The env settings (``arena.make_config`` keys) a checkpoint's policy needs to be driven: its
    own observation layout and, when that layout holds the misbehaviour checks' ``suspicion``
    field, the checks it was trained with (the field exists only with them, and its values mean
    what those tolerances make them mean). Everything else about the env is the caller's."""
    env = meta["config"]["env"]
    settings = {"observation": dict(env["observation"])}
    if "suspicion" in env["observation"].get("extra_fields", ()):
        settings["misbehaviour"] = dict(env["misbehaviour"])
    return settings


def load_policy(path: str | Path, *, observation_size: int | None = None) -> tuple[BasePolicy, dict]:
    """The policy and metadata of a checkpoint, after the hash, format and shape checks."""
    path = Path(path)
    meta = read_meta(path)
    size = int(meta["observation"]["size"])
    if observation_size is not None and observation_size != size:
        raise CheckpointError(f"{path}: the checkpoint expects observations of size {size}, "
                              f"the env gives {observation_size}")
    if file_sha256(path / WEIGHTS) != meta.get("weights_sha256"):
        raise CheckpointError(f"{path / WEIGHTS}: SHA-256 does not match meta.json (truncated or tampered)")
    policy_class = POLICY_CLASSES.get(meta.get("algorithm"))
    if policy_class is None:
        raise CheckpointError(f"{path}: unknown algorithm {meta.get('algorithm')!r}; known: {sorted(POLICY_CLASSES)}")
    try:
        encoder = extractor_kwargs(meta.get("features_extractor"))
        policy = policy_class(
            gymnasium.spaces.Box(-np.inf, np.inf, (size,), np.float32),
            gymnasium.spaces.Discrete(int(meta["action_space"]["n"])),
            lr_schedule=lambda _: 0.0, net_arch=meta["net_arch"], **encoder,
        )
    except (ValueError, KeyError, TypeError) as exc:
        raise CheckpointError(f"{path}: meta.json describes no architecture this code can build ({exc})") from None
    try:
        load_model(policy, str(path / WEIGHTS), strict=True)
    except (SafetensorError, OSError) as exc:
        raise CheckpointError(f"{path / WEIGHTS}: not a safetensors file ({exc})") from None
    except RuntimeError as exc:
        raise CheckpointError(f"{path}: weights do not fit the architecture in meta.json ({exc})") from None
    policy.set_training_mode(False)
    return policy, meta


def checkpoint_role(meta: dict) -> str:
    """The role a checkpoint's policy plays ("ego" for checkpoints from before roles existed)."""
    return str(meta.get("role", "ego"))


class LearnedEgo:
    """A learned policy behind the same interface as the scripted egos: ``act(observations)``.

    Acts greedily (the most probable action), in one batched forward pass for all its agents.
    ``role`` is the slot it fills ("ego" or "attacker"): a checkpoint of another role is refused,
    and so is one whose observation or action size differs from that role's in ``env``.
    """

    def __init__(self, path: str | Path, *, env=None, role: str = "ego") -> None:
        meta = read_meta(path)
        if checkpoint_role(meta) != role:
            raise CheckpointError(f"{path}: a checkpoint of an {checkpoint_role(meta)} policy, "
                                  f"but the slot needs an {role} policy")
        size = None
        if env is not None:
            agents = [a for a in env.possible_agents if env.roles[a] == role]
            if not agents:
                raise CheckpointError(f"{path}: the env has no {role} agent for this policy")
            size = env.observation_space(agents[0]).shape[0]
            actions = env.action_space(agents[0]).n
            if int(meta["action_space"]["n"]) != actions:
                raise CheckpointError(f"{path}: the checkpoint has {meta['action_space']['n']} actions, "
                                      f"the env's {role} has {actions}")
        self.policy, self.meta = load_policy(path, observation_size=size)
        self.role = role
        self.name = checkpoint_name(self.meta, path)

    def act(self, observations: dict[str, np.ndarray]) -> dict[str, int]:
        return greedy_actions(self.policy, observations)


def greedy_actions(policy: BasePolicy, observations: dict[str, np.ndarray]) -> dict[str, int]:
    """Each agent's most probable action under an SB3 ``policy``, in one batched forward pass."""
    if not observations:
        return {}
    agents = list(observations)
    actions = inference.greedy_actions(policy, np.stack([observations[a] for a in agents]))
    return {agent: int(action) for agent, action in zip(agents, actions)}
