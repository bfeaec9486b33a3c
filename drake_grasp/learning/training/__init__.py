"""Training loops of the learned models."""
