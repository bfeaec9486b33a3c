"""Experiments: scene rendering, demos, benchmarks and campaigns, and the one report writer."""
