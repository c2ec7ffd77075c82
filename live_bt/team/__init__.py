"""The team side: the search server, its region registry, viewpoints and the entropy search map."""
