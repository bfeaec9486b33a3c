"""Evaluation of the learned models on their datasets (the papers' Table I / Table II metrics)."""
