"""Drawing: frames in Meshcat, plots of results, stills of the robots."""
