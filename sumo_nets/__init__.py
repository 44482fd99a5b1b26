"""Scenario data only: one folder per scenario.

Each folder holds the plain XML sources (``nodes.nod.xml``, ``edges.edg.xml``,
``connections.con.xml``), the net built from them by SUMO's ``netconvert``
(``<name>.net.xml``, committed; ``python -m arena.netbuild`` rebuilds it and
``python -m arena.netbuild --check`` verifies it), the vehicle types and one route
per movement (``routes.rou.xml``) and a scenario description (``scenario.json``).
This package holds no code: it exists so that the data installs with the project.
"""
