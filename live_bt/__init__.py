"""live_bt: a behavior-tree mission executive for multi-robot visual search (LIVE).

The method (maps, ray casting, search map, LTF/STF/DF perception, inspection regions, coverage
planning, waypoint manager, search server, YAML behavior trees) lives here and knows no robot;
robots are plugins found through the ``live_bt.robots`` entry-point group.
"""

__version__ = "0.1.0"
