"""The MPCNN's layers as the paper gives them."""

import pytest
import torch

from drake_grasp.learning.models.mpcnn import CLASSES, MPCNN, normalise


def test_layer_shapes_and_size_are_the_papers():
    net = MPCNN()
    x = torch.randn(2, 1, 46, 46)
    shapes = []
    for layer in net.features:
        x = layer(x)
        shapes.append(tuple(x.shape[1:]))
    assert shapes == [(6, 40, 40), (6, 40, 40), (6, 20, 20), (16, 14, 14), (16, 14, 14), (16, 7, 7), (540, 1, 1),
                      (540, 1, 1)]
    assert net(torch.randn(3, 1, 46, 46)).shape == (3, CLASSES)
    assert net.classifier[1].out_features == 160
    assert sum(p.numel() for p in net.parameters()) == 522_564


def test_each_crop_is_normalised_and_the_input_size_checked():
    images = torch.rand(4, 1, 46, 46) * 200 + 30
    n = normalise(images)
    assert torch.allclose(n.flatten(1).mean(1), torch.zeros(4), atol=1e-5)
    assert torch.allclose(n.flatten(1).std(1, unbiased=False), torch.ones(4), atol=1e-4)
    net = MPCNN().eval()
    with torch.no_grad():
        assert torch.allclose(net(images), net(images * 3 + 7), atol=1e-4)  # exposure does not matter
    with pytest.raises(ValueError, match="46"):
        net(torch.zeros(1, 1, 32, 32))
