"""Worlds: the map, targets, clutter, people, initial conditions and target sets of a bench world."""
