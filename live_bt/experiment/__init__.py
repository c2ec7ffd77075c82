"""`live-bt bench`: the paper's experiment in simulation (settings x initial conditions x target sets x seeds)."""
