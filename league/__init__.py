"""League: learned attackers and egos training alternately on Ray rollout workers.

Not built yet (issue 5).
"""
