"""The MPCNN of pose-class (Yu et al., Sec. III-B and Fig. 4): a max-pooling convolutional network whose 44
outputs are the object-pose classes.

Input: a 46x46 grey crop, normalised to zero mean and unit variance per image (the paper's input layer).
C1 7x7 convolution -> 6 maps of 40x40; S2 2x2 max-pooling -> 20x20; C3 7x7 -> 16 maps of 14x14; S4 -> 7x7;
C5 7x7 -> 540 maps of 1x1, fully connected to F6's 160 hidden units; the output layer encodes the 44 classes.
The paper does not name its non-linearity; this net uses tanh, as the max-pooling CNNs it builds on (Ciresan
et al.) do. 522,564 weights; about 1.9 M multiply-adds a crop.
"""

from __future__ import annotations

import torch
from torch import nn

INPUT_SIZE = 46
CLASSES = 44


def normalise(images: torch.Tensor, eps: float = 1e-6) -> torch.Tensor:
    """Each image (N, 1, H, W) to zero mean and unit variance (a flat image to zeros)."""
    flat = images.flatten(1)
    mean = flat.mean(dim=1, keepdim=True)
    std = flat.std(dim=1, keepdim=True, unbiased=False)
    return ((flat - mean) / (std + eps)).view_as(images)


class MPCNN(nn.Module):
    def __init__(self, classes: int = CLASSES):
        super().__init__()
        self.features = nn.Sequential(
            nn.Conv2d(1, 6, 7), nn.Tanh(), nn.MaxPool2d(2),  # C1 -> 6@40x40, S2 -> 6@20x20
            nn.Conv2d(6, 16, 7), nn.Tanh(), nn.MaxPool2d(2),  # C3 -> 16@14x14, S4 -> 16@7x7
            nn.Conv2d(16, 540, 7), nn.Tanh(),  # C5 -> 540@1x1
        )
        self.classifier = nn.Sequential(nn.Flatten(), nn.Linear(540, 160), nn.Tanh(), nn.Linear(160, classes))

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """(N, 1, 46, 46) grey crops, any scale -> (N, classes) logits (each crop normalised first)."""
        if images.shape[1:] != (1, INPUT_SIZE, INPUT_SIZE):
            raise ValueError(f"MPCNN takes (N, 1, {INPUT_SIZE}, {INPUT_SIZE}) crops, got {tuple(images.shape)}")
        return self.classifier(self.features(normalise(images)))
