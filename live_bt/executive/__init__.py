"""The executive: assembles a run and drives each robot's tree, perception and server link."""
