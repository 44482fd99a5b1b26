"""Ego policies: scripted baselines now; learned PPO/DQN egos, training and evaluation later (issue 4).

A policy maps a dict of observations (agent -> vector) to a dict of actions (agent -> 0, 1, 2:
speed up, keep, slow down), so one object drives every ego at once.
"""
