"""A permutation-invariant encoder of the slotted observation (a Deep Sets feature extractor).

The observation lists other vehicles nearest first, so the same car moves from slot to slot as
traffic moves, and a flat MLP has to learn "brake for the car ahead" once per slot. This
extractor reads the observation as a set instead (Zaheer et al. 2017, "Deep Sets"; the same
idea as the ego-attention of Leurent & Mercat 2019 for intersections):

* the ego's own slot, over the stacked frames, goes through an MLP (``own``);
* every other slot of every frame becomes one element: its fields, a one-hot of its frame
  (with ``frame_stack`` > 1), a flag for "another ego", and the ego's own newest slot, so each
  element is judged relative to the ego; one shared MLP (``phi``) maps each element, and a max
  over the *present* elements (the layout's "present" field; empty slots are left out) pools
  them;
* the features are ``[own, pooled]``; SB3's policy and value heads (``net_arch``) follow.

It needs the "present" field in the observation (``extra_fields``). Everything it is built
from is plain data (:meth:`SlotSetExtractor.spec_of`), which checkpoints store, so a checkpoint
rebuilds it without unpickling anything.
"""
from __future__ import annotations

import gymnasium
import torch as th
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

EXTRACTORS = ("flat", "slot_set")
"""Names of the observation encoders: "flat" is SB3's (the observation as one vector)."""


def _mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        layers += [nn.Linear(a, b), nn.ReLU()]
    return nn.Sequential(*layers)


class SlotSetExtractor(BaseFeaturesExtractor):
    """See the module docstring.

    Args:
        observation_space: the flat observation Box of the layout below.
        fields_per_slot: field names of one slot (the layout's ``fields_per_slot``).
        slots: slots per frame (1 own + other egos + vehicles).
        other_egos: how many of the slots after the own one hold other egos.
        frame_stack: frames in the observation, oldest first.
        hidden: sizes of the hidden layers of ``phi`` and ``own``; the last is each one's output.
    """

    def __init__(self, observation_space: gymnasium.spaces.Box, *, fields_per_slot: list[str], slots: int,
                 other_egos: int, frame_stack: int, hidden: list[int] = (64, 64)) -> None:
        if "present" not in fields_per_slot:
            raise ValueError("slot_set extractor: the observation needs the 'present' field (extra_fields)")
        fields = len(fields_per_slot)
        if observation_space.shape[0] != fields * slots * frame_stack:
            raise ValueError(f"slot_set extractor: {fields} fields x {slots} slots x {frame_stack} frames is not "
                             f"the observation size {observation_space.shape[0]}")
        hidden = list(hidden)
        super().__init__(observation_space, features_dim=2 * hidden[-1])
        self.fields, self.slots, self.frames, self.other_egos = fields, slots, frame_stack, other_egos
        self.present = fields_per_slot.index("present")
        element = fields + (frame_stack if frame_stack > 1 else 0) + 1 + fields
        self.phi = _mlp([element, *hidden])
        self.own = _mlp([fields * frame_stack, *hidden])
        is_ego = th.zeros(slots - 1)
        is_ego[:other_egos] = 1.0
        frame_code = th.eye(frame_stack) if frame_stack > 1 else th.zeros(frame_stack, 0)
        # constant per-element codes: (frames, slots - 1, codes)
        codes = th.cat([frame_code[:, None, :].expand(frame_stack, slots - 1, frame_code.shape[1]),
                        is_ego[None, :, None].expand(frame_stack, slots - 1, 1)], dim=2)
        self.register_buffer("codes", codes, persistent=False)

    @staticmethod
    def spec_of(layout: dict, hidden: list[int] = (64, 64)) -> dict:
        """The extractor's keyword arguments from an observation layout (``ObservationLayout.describe()``)."""
        counts = layout["slots"]
        return {"fields_per_slot": list(layout["fields_per_slot"]),
                "slots": 1 + counts["other_egos"] + counts["vehicles"], "other_egos": counts["other_egos"],
                "frame_stack": layout["frame_stack"], "hidden": list(hidden)}

    SPARSE_FROM_ROWS = 64
    """Batches of at least this many observations (the updates' minibatches and the fits) run phi
    only on the present slots; smaller ones (driving: one to three egos) run it on every slot."""

    def forward(self, observations: th.Tensor) -> th.Tensor:
        batch = observations.shape[0]
        grid = observations.reshape(batch, self.frames, self.slots, self.fields)
        own = grid[:, :, 0, :]                                   # (B, K, F)
        others = grid[:, :, 1:, :]                               # (B, K, S-1, F)
        newest_own = own[:, -1:, None, :].expand(batch, self.frames, self.slots - 1, self.fields)
        codes = self.codes.expand(batch, *self.codes.shape)
        inputs = th.cat([others, codes, newest_own], dim=3)      # (B, K, S-1, E)
        present = others[..., self.present] > 0.5                # (B, K, S-1)
        if batch < self.SPARSE_FROM_ROWS:
            elements = th.where(present[..., None], self.phi(inputs), -1e9)
        else:
            # phi on the present slots only (about two thirds of them in the fine-tune's traffic),
            # the empty ones at -1e9 as above: 0.73 of a PPO minibatch's time (benchmarks/README.md,
            # 2026-12-24). The features are the same to the last bit in every batch tried; the weight
            # gradients sum over fewer rows, so they differ from the dense form's in the last bits.
            # Driving batches keep the dense form: a matrix product of one to three rows may round
            # differently with fewer of them, and every drive test stays as it was, bit for bit.
            flat = inputs.reshape(-1, inputs.shape[-1])
            index = present.reshape(-1).nonzero().squeeze(1)
            encoded = self.phi(flat.index_select(0, index))
            elements = encoded.new_full((len(flat), encoded.shape[1]), -1e9).index_copy(0, index, encoded)
        pooled = elements.reshape(batch, -1, elements.shape[-1]).amax(dim=1)
        pooled = th.where(present.reshape(batch, -1).any(dim=1, keepdim=True), pooled, 0.0)  # no one else: 0
        return th.cat([self.own(own.reshape(batch, -1)), pooled], dim=1)


def policy_kwargs(net_arch, extractor: str, layout: dict, hidden=(64, 64), shared: bool = True) -> dict:
    """SB3 ``policy_kwargs`` for an MLP head ``net_arch`` on the encoder ``extractor`` (see EXTRACTORS);
    ``shared`` False gives the value function an encoder of its own."""
    if extractor not in EXTRACTORS:
        raise ValueError(f"extractor: must be one of {EXTRACTORS}, got {extractor!r}")
    kwargs: dict = {"net_arch": list(net_arch)}
    if extractor == "slot_set":
        kwargs["features_extractor_class"] = SlotSetExtractor
        kwargs["features_extractor_kwargs"] = SlotSetExtractor.spec_of(layout, hidden)
    if not shared:
        kwargs["share_features_extractor"] = False
    return kwargs


def extractor_meta(policy) -> dict | None:
    """The encoder of an SB3 policy as plain data for a checkpoint (None: SB3's flat one, shared
    by the policy and the value function)."""
    shared = getattr(policy, "share_features_extractor", True)
    if getattr(policy, "features_extractor_class", None) is SlotSetExtractor:
        meta = {"class": "slot_set", "kwargs": dict(policy.features_extractor_kwargs)}
    elif not shared:
        meta = {"class": "flat"}
    else:
        return None
    if not shared:
        meta["shared"] = False
    return meta


def extractor_kwargs(meta: dict | None) -> dict:
    """``policy_kwargs`` entries that rebuild the encoder a checkpoint's metadata names."""
    if not meta:
        return {}
    if meta.get("class") not in EXTRACTORS:
        raise ValueError(f"unknown feature extractor {meta.get('class')!r}; known: {EXTRACTORS}")
    kwargs: dict = {}
    if meta["class"] == "slot_set":
        kwargs = {"features_extractor_class": SlotSetExtractor, "features_extractor_kwargs": dict(meta["kwargs"])}
    if meta.get("shared", True) is False:
        kwargs["share_features_extractor"] = False
    return kwargs
