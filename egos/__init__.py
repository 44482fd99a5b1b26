"""Ego policies and how they are learned.

* baselines: scripted egos (``egos.scripted``), the CAM-trusting ego and its teacher presets
  (``egos.rule_based``), SUMO's own driver; learned checkpoints behind the same interface
  (``egos.checkpoint.LearnedEgo``), all by name through ``egos.policies.make_policy``;
* learning: one learner for every entry point (``egos.learner``), shared-policy PPO and DQN
  (``egos.marl``), warm starts (``egos.pretrain``, ``python -m egos.warm_start``), training
  (``python -m egos.train``) and sigma sweeps (``python -m egos.sweep``);
* evaluation: drive tests on a seed split (``python -m egos.evaluate``) and the sigma tables.

A policy maps a dict of observations (agent -> vector) to a dict of actions (agent -> 0, 1, 2:
speed up, keep, slow down), so one object drives every ego at once.
"""
