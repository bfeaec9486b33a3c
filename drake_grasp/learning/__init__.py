"""Learned models: networks (``models/``), data readers (``data/``: Cornell, the pose database), training and evaluation loops."""
