"""Shipped missions, trees and worlds (found through importlib.resources)."""
