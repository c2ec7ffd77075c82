"""What a run leaves behind: the run log kept as it goes, result.json, plots and the MCAP bag."""
