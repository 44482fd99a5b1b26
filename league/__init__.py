"""The league: learned attackers and egos train alternately, on Ray rollout workers.

Modules, one idea each:

* ``players``      who plays (learners' snapshots and fixed scripted members) and spec strings;
* ``payoff``       the ego x attacker table of attack success (decayed counts, NaN unplayed);
* ``ratings``      Elo, one update per match;
* ``matchmaking``  PFSP and uniform opponent distributions (pure functions);
* ``matches``      the env and policies of a pair, drive tests of a pair, and ``RoleView``
                   (one role's agents, the other role driven by a drawn opponent) for training;
* ``store``        the run directory's SQLite store, one transaction per phase;
* ``run``          the alternating loop (``League``), resumable at phase boundaries;
* ``rollouts``     Ray actors: evaluation chunks and PPO fragments, restarted when killed;
* ``results``      a run in one call for notebooks (``load_run``), replays of an episode;
* ``plots``        the notebooks' figures;
* ``exploit``      exploitability: a fresh attacker trained against one frozen ego, measured;
* ``__main__``     ``python -m league train | pit | exploit | status``.

Imports run one way: ``league`` uses ``arena``, ``egos`` and ``adversaries`` (its kinds by name,
through the registry; the interceptor rule directly); nothing below imports ``league``.
"""
