"""The behavior-tree node library on py_trees: coverage following, inspection preemption, recovery."""
