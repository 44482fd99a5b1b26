"""Adversaries: scripted passive-non-evident and active-evident vehicles and the CAM attack library.

Not built yet (issue 3). The world already has the seams they plug into: the per-sender CAM
hook (``arena.cam.CamChannel.set_hook``), the "adversary" vehicle role, and ``sigma`` in the
env config (the arena refuses sigma > 0 until adversary kinds exist).
"""
