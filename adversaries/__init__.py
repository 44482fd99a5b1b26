"""Adversaries: the CAM attack library and the adversary kinds that sigma brings (Sec. III-B).

* ``attacks``: CAM falsifications (eq. 5) after the VeReMi / F2MD families, each a seeded
  transformation of a sender's true CAM and history into its claim.
* ``passive``: the passive-non-evident kind: drives as SUMO's safe driver, lies plausibly.
* ``active``: the active-evident kind: hunts an ego, breaks rules, lies implausibly.

They plug into the world through entry points (``setup.cfg``, groups ``arena.adversaries`` and
``arena.cam_attacks``); ``arena`` never imports this package.
"""
