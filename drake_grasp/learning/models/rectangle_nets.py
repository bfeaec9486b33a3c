"""The grasp-rectangle networks, each with its own label encoding, loss and decoding into grasp rectangles.

* :class:`GraspMapNet` (``compact``, the shipped default): a small fully-convolutional encoder-decoder
  (GG-CNN / GR-ConvNet-like, about 0.3 M weights) that predicts, at every second input pixel, a grasp quality
  (how near a good rectangle's centre the pixel is) and the cos 2theta, sin 2theta, opening and jaw of that
  rectangle. Decoding takes the best local maxima of the smoothed quality map.
* :class:`VGG16TwoHead` and :class:`ResNet50TwoHead`: the paper's design (sec. V-B): an ImageNet backbone whose
  last fully connected layer is replaced by two heads, a 20-bin angle classifier (cross-entropy) and an
  (x, y, opening, jaw) regressor (squared error); the two losses are summed. Their layers carry torchvision's
  names, so a user's torchvision-style state_dict loads into the backbone (:func:`load_backbone_state_dict`).
* :class:`GRConvNetSized`: a network of GR-ConvNet's size and shape (1.9 M weights, 224x224x4 in, full-resolution
  maps out), the baseline ``drake-grasp bench`` times the compact model against.

Every model takes an (N, C, S, S) input and works in the input's pixels; the predictor
(:mod:`drake_grasp.learning.training.rectangle_nets`) maps rectangles between the input and the camera image.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from drake_grasp.errors import UserError
from drake_grasp.perception.rectangles import ANGLE_BINS, GraspRectangle, angle_to_bin, bin_to_angle

Prediction = tuple[GraspRectangle, float]  # a rectangle in input pixels and its score in [0, 1]
MAP_CHANNELS = ("quality", "cos2theta", "sin2theta", "opening", "jaw")
SIZE_UNIT_PX = 50.0  # the opening and jaw maps are in units of this many input pixels
SPREAD = 0.25  # a rectangle's quality bump: its standard deviations over its opening (along) and jaw (across)
REGRESSED = 0.3  # the angle and size maps are learnt where the quality target is at least this
NEGATIVE_WEIGHT = 4.0  # the quality loss weighs up to this much more at a bad rectangle's centre


def _conv_bn_relu(inputs: int, outputs: int, stride: int = 1, dilation: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(inputs, outputs, 3, stride, padding=dilation, dilation=dilation, bias=False),
                         nn.BatchNorm2d(outputs), nn.ReLU(inplace=True))


class _Residual(nn.Module):
    """Two 3x3 convolutions (dilated by ``dilation``) around an identity shortcut."""

    def __init__(self, channels: int, dilation: int = 1):
        super().__init__()
        self.body = nn.Sequential(
            _conv_bn_relu(channels, channels, dilation=dilation),
            nn.Conv2d(channels, channels, 3, padding=dilation, dilation=dilation, bias=False),
            nn.BatchNorm2d(channels))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(x + self.body(x))


class PixelwiseGraspModel(nn.Module):
    """A model whose output is the five :data:`MAP_CHANNELS` maps at ``stride`` input pixels a cell: cell (i, j)
    stands for the input point (stride * j + (stride - 1) / 2, stride * i + (stride - 1) / 2), as a stride-s resize
    places it. Holds the label encoding, the loss and the decoding of every pixel-wise model."""

    stride = 1
    kind = "maps"

    def cell_point(self, rows: np.ndarray | float, cols: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """The input point (x, y) of cells (fractional ones too)."""
        offset = (self.stride - 1) / 2
        return self.stride * cols + offset, self.stride * rows + offset

    def _bumps(self, rectangles: Sequence[GraspRectangle], size: int,
               maps: np.ndarray | None = None) -> np.ndarray:
        """The largest of the rectangles' bumps on a ``size`` square of cells: each a Gaussian about the rectangle's
        centre with standard deviations of :data:`SPREAD` times its opening along it and its jaw across it (at least
        a cell). With ``maps`` (4, size, size), the cos 2theta, sin 2theta, opening and jaw of the rectangle whose
        bump is the largest are written there."""
        largest = np.zeros((size, size), np.float32)
        points, _ = self.cell_point(np.zeros(size), np.arange(size))
        for r in rectangles:
            spread_u, spread_v = (max(SPREAD * extent, float(self.stride)) for extent in (r.opening, r.jaw))
            reach = 3 * max(spread_u, spread_v)
            cols = slice(*np.searchsorted(points, [r.x - reach, r.x + reach]))
            rows = slice(*np.searchsorted(points, [r.y - reach, r.y + reach]))
            dx, dy = points[cols][None, :] - r.x, points[rows][:, None] - r.y
            c, s = np.cos(r.theta), np.sin(r.theta)
            along, across = dx * c - dy * s, dx * s + dy * c  # on the opening axis (cos, -sin) and across it
            bump = np.exp(-0.5 * ((along / spread_u) ** 2 + (across / spread_v) ** 2)).astype(np.float32)
            here = largest[rows, cols]
            larger = bump > here
            here[larger] = bump[larger]
            if maps is not None:
                maps[:, rows, cols][:, larger] = np.array([np.cos(2 * r.theta), np.sin(2 * r.theta),
                                                           r.opening / self.size_unit_px, r.jaw / self.size_unit_px],
                                                          np.float32)[:, None]
        return largest

    def encode(self, rectangles: Sequence[GraspRectangle], input_px: int, rng: np.random.Generator | None = None,
               negatives: Sequence[GraspRectangle] = ()) -> dict[str, np.ndarray]:
        """Training targets of one input from its good rectangles (input pixels; ``rng`` unused): ``quality``, their
        bumps (a maximum marks a rectangle's centre), ``maps``, the angle and sizes of the rectangle whose bump is the
        largest, and ``weight``, each cell's weight in the quality loss: 1, and up to :data:`NEGATIVE_WEIGHT` more
        under the bumps of the bad rectangles ``negatives`` (hard negatives: too wide, off the object...)."""
        size = input_px // self.stride
        maps = np.zeros((4, size, size), np.float32)
        quality = self._bumps(rectangles, size, maps)
        weight = 1.0 + NEGATIVE_WEIGHT * self._bumps(negatives, size)
        return {"quality": quality, "maps": maps, "weight": weight}

    def loss(self, output: torch.Tensor, targets: Mapping[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        """Binary cross-entropy of the quality map over every cell plus the smooth-L1 error of the angle and size
        maps about the rectangles' centres (where decoding reads them)."""
        quality = targets["quality"].float()
        quality_loss = F.binary_cross_entropy_with_logits(output[:, 0], quality, weight=targets["weight"],
                                                          pos_weight=torch.tensor(4.0))
        inside = (quality >= REGRESSED).unsqueeze(1).expand(-1, 4, -1, -1)
        maps = output[:, 1:]
        regression = (F.smooth_l1_loss(maps[inside], targets["maps"][inside], beta=0.1) if inside.any()
                      else maps.sum() * 0.0)
        total = quality_loss + regression
        return total, {"quality": quality_loss.item(), "regression": regression.item()}

    def decode(self, output: torch.Tensor, *, top_k: int = 1, min_score: float = 0.0,
               sigma: float = 1.0, min_distance: int = 2) -> list[Prediction]:
        """One input's maps (5, h, w) -> up to ``top_k`` rectangles at the local maxima of the quality map
        (sigmoid, Gaussian-smoothed by ``sigma`` cells, maxima at least ``min_distance`` cells apart) whose
        smoothed quality is at least ``min_score``, best first, in input pixels. Each rectangle's centre, angle
        and sizes are the smoothed quality's weighted means over the 3x3 cells about its maximum."""
        maps = output.detach().float().numpy()
        quality = cv2.GaussianBlur(1.0 / (1.0 + np.exp(-maps[0])), (0, 0), sigma)
        kernel = np.ones((2 * min_distance + 1, 2 * min_distance + 1), np.uint8)
        peaks = (quality >= cv2.dilate(quality, kernel)) & (quality >= min_score)
        index = np.flatnonzero(peaks)
        index = index[np.argsort(-quality.flat[index], kind="stable")][:top_k]
        height, width = quality.shape
        predictions = []
        for row, col in zip(*np.divmod(index, width)):
            rows, cols = slice(max(row - 1, 0), min(row + 2, height)), slice(max(col - 1, 0), min(col + 2, width))
            weight = quality[rows, cols] / quality[rows, cols].sum()
            grid_rows, grid_cols = np.mgrid[rows, cols]
            x, y = self.cell_point((weight * grid_rows).sum(), (weight * grid_cols).sum())
            cos2, sin2, opening, jaw = (maps[1:, rows, cols] * weight).sum(axis=(1, 2))
            predictions.append((GraspRectangle(float(x), float(y), 0.5 * float(np.arctan2(sin2, cos2)),
                                               max(float(opening), 0.0) * self.size_unit_px,
                                               max(float(jaw), 0.0) * self.size_unit_px),
                                float(quality[row, col])))
        return predictions


class GraspMapNet(PixelwiseGraspModel):
    """The compact model: a stride-2 stem, a stride-4 stage with a residual block, a stride-8 stage of residual
    blocks dilated 1, 2 and 4 (a receptive field of about 220 input pixels), and a decoder that upsamples twice,
    each time joined by the encoder's map of that size, to the five maps at stride 2. ``in_channels``: RGB and the
    height above the scene (see the training module's input geometry)."""

    stride = 2

    def __init__(self, *, in_channels: int = 4, widths: Sequence[int] = (16, 32, 64),
                 dilations: Sequence[int] = (1, 2, 4), size_unit_px: float = SIZE_UNIT_PX):
        super().__init__()
        a, b, c = widths
        self.size_unit_px = float(size_unit_px)
        self.stem = _conv_bn_relu(in_channels, a, stride=2)
        self.down1 = nn.Sequential(_conv_bn_relu(a, b, stride=2), _Residual(b))
        self.down2 = nn.Sequential(_conv_bn_relu(b, c, stride=2), *[_Residual(c, d) for d in dilations])
        self.up1 = _conv_bn_relu(c + b, b)
        self.up2 = _conv_bn_relu(b + a, a)
        self.head = nn.Conv2d(a, len(MAP_CHANNELS), 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(N, C, S, S) with S a multiple of 8 -> (N, 5, S/2, S/2): quality logits, cos 2theta, sin 2theta,
        opening and jaw (in :data:`SIZE_UNIT_PX`)."""
        if x.shape[-1] % 8 or x.shape[-2] % 8:
            raise ValueError(f"GraspMapNet takes inputs a multiple of 8 pixels wide, got {tuple(x.shape)}")
        x1 = self.stem(x)
        x2 = self.down1(x1)
        x3 = self.down2(x2)
        y = self.up1(torch.cat([F.interpolate(x3, scale_factor=2.0, mode="bilinear"), x2], 1))
        y = self.up2(torch.cat([F.interpolate(y, scale_factor=2.0, mode="bilinear"), x1], 1))
        return self.head(y)


class GRConvNetSized(PixelwiseGraspModel):
    """GR-ConvNet's generative residual network (Kumra et al.; skumra/robotic-grasping's ``GenerativeResnet``,
    channel size 32) with a fifth head for the jaw: a 9x9 convolution, two stride-2 4x4 convolutions, five
    residual blocks of 128 channels at a quarter resolution, three transposed convolutions back, 2x2 heads.
    1.9 M weights; 224x224x4 in, the five maps at full resolution out. The benchmark's baseline."""

    stride = 1

    def __init__(self, *, in_channels: int = 4, size_unit_px: float = SIZE_UNIT_PX):
        super().__init__()
        self.size_unit_px = float(size_unit_px)

        def block(layer: nn.Module, channels: int) -> nn.Sequential:
            return nn.Sequential(layer, nn.BatchNorm2d(channels), nn.ReLU(inplace=True))

        self.encoder = nn.Sequential(block(nn.Conv2d(in_channels, 32, 9, padding=4), 32),
                                     block(nn.Conv2d(32, 64, 4, stride=2, padding=1), 64),
                                     block(nn.Conv2d(64, 128, 4, stride=2, padding=1), 128))
        self.residuals = nn.Sequential(*[_Residual(128) for _ in range(5)])
        self.decoder = nn.Sequential(
            block(nn.ConvTranspose2d(128, 64, 4, stride=2, padding=1, output_padding=1), 64),
            block(nn.ConvTranspose2d(64, 32, 4, stride=2, padding=2, output_padding=1), 32),
            nn.ConvTranspose2d(32, 32, 9, padding=4))
        self.heads = nn.ModuleList(nn.Conv2d(32, 1, 2) for _ in MAP_CHANNELS)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.decoder(self.residuals(self.encoder(x)))
        return torch.cat([head(y) for head in self.heads], 1)


def grconvnet_sized() -> GRConvNetSized:
    """The benchmark's GR-ConvNet-sized baseline, in inference mode."""
    return GRConvNetSized().eval()


class TwoHeadGraspModel(nn.Module):
    """The paper's two heads on a backbone's pooled features (sec. V-B): ``angle_head``, 20 angle classes of
    9 deg (softmax, cross-entropy), and ``rect_head``, the rectangle's (x, y, opening, jaw) in tenths of the
    input's side (squared error); the loss is their sum. A sample's target is one of its good rectangles, drawn
    at random, the usual choice for a single-grasp regressor. Subclasses build ``pooled(x) -> (N, F)``."""

    kind = "two_head"
    backbone_head: tuple[str, ...] = ()  # the state_dict keys of torchvision's own classifier, not loaded

    def __init__(self, features: int, input_px: int):
        super().__init__()
        self.input_px = int(input_px)
        self.angle_head = nn.Linear(features, ANGLE_BINS)
        self.rect_head = nn.Linear(features, 4)

    @property
    def rect_unit_px(self) -> float:
        return self.input_px / 10.0

    def pooled(self, x: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(N, 3, S, S) -> (N, 24): 20 angle logits, then (x, y, opening, jaw) in tenths of the input."""
        f = self.pooled(x)
        return torch.cat([self.angle_head(f), self.rect_head(f)], 1)

    def encode(self, rectangles: Sequence[GraspRectangle], input_px: int, rng: np.random.Generator | None = None,
               negatives: Sequence[GraspRectangle] = ()) -> dict[str, np.ndarray]:
        """One of the good rectangles whose centre lies in the input (any, when none does), drawn by ``rng``
        (the first without one): its angle class and its box in tenths of the input (``negatives`` unused)."""
        inside = [r for r in rectangles if 0 <= r.x < input_px and 0 <= r.y < input_px] or list(rectangles)
        r = inside[int(rng.integers(len(inside))) if rng is not None else 0]
        unit = self.rect_unit_px
        return {"angle": np.int64(angle_to_bin(r.theta)),
                "rect": np.array([r.x / unit, r.y / unit, r.opening / unit, r.jaw / unit], np.float32)}

    def loss(self, output: torch.Tensor, targets: Mapping[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        angle = F.cross_entropy(output[:, :ANGLE_BINS], targets["angle"])
        rect = F.mse_loss(output[:, ANGLE_BINS:], targets["rect"])
        return angle + rect, {"angle": angle.item(), "rect": rect.item()}

    def decode(self, output: torch.Tensor, *, top_k: int = 1, min_score: float = 0.0) -> list[Prediction]:
        """One input's output (24,) -> the regressed box at each of the ``top_k`` likeliest angle classes (the
        classes' centres) whose probability is at least ``min_score``, best first."""
        out = output.detach().float()
        probability = torch.softmax(out[:ANGLE_BINS], 0).numpy()
        x, y, opening, jaw = (out[ANGLE_BINS:].numpy() * self.rect_unit_px).tolist()
        order = np.argsort(-probability, kind="stable")[:top_k]
        return [(GraspRectangle(x, y, bin_to_angle(int(k)), max(opening, 0.0), max(jaw, 0.0)), float(probability[k]))
                for k in order if probability[k] >= min_score]


_VGG16_LAYERS = (64, 64, "M", 128, 128, "M", 256, 256, 256, "M", 512, 512, 512, "M", 512, 512, 512, "M")


class VGG16TwoHead(TwoHeadGraspModel):
    """VGG-16 (Simonyan and Zisserman) as torchvision lays it out (``features.N``, ``classifier.0``,
    ``classifier.3``) with the paper's two heads in place of its last fully connected layer."""

    backbone_head = ("classifier.6.weight", "classifier.6.bias")

    def __init__(self, *, in_channels: int = 3, input_px: int = 224):
        super().__init__(4096, input_px)
        layers: list[nn.Module] = []
        channels = in_channels
        for v in _VGG16_LAYERS:
            if v == "M":
                layers.append(nn.MaxPool2d(2, 2))
            else:
                layers += [nn.Conv2d(channels, v, 3, padding=1), nn.ReLU(inplace=True)]
                channels = v
        self.features = nn.Sequential(*layers)
        self.avgpool = nn.AdaptiveAvgPool2d((7, 7))
        self.classifier = nn.Sequential(nn.Linear(512 * 7 * 7, 4096), nn.ReLU(inplace=True), nn.Dropout(0.5),
                                        nn.Linear(4096, 4096), nn.ReLU(inplace=True), nn.Dropout(0.5))
        for m in self.modules():  # torchvision's initialisation
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
                nn.init.zeros_(m.bias)
            elif isinstance(m, nn.Linear):
                nn.init.normal_(m.weight, 0, 0.01)
                nn.init.zeros_(m.bias)

    def pooled(self, x: torch.Tensor) -> torch.Tensor:
        return self.classifier(torch.flatten(self.avgpool(self.features(x)), 1))


class _Bottleneck(nn.Module):
    """torchvision's ResNet v1.5 bottleneck: 1x1, 3x3 (strided), 1x1 to four times ``planes``."""

    def __init__(self, inputs: int, planes: int, stride: int = 1):
        super().__init__()
        self.conv1 = nn.Conv2d(inputs, planes, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(planes)
        self.conv2 = nn.Conv2d(planes, planes, 3, stride, padding=1, bias=False)
        self.bn2 = nn.BatchNorm2d(planes)
        self.conv3 = nn.Conv2d(planes, planes * 4, 1, bias=False)
        self.bn3 = nn.BatchNorm2d(planes * 4)
        self.downsample = (nn.Sequential(nn.Conv2d(inputs, planes * 4, 1, stride, bias=False),
                                         nn.BatchNorm2d(planes * 4))
                           if stride != 1 or inputs != planes * 4 else None)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.bn1(self.conv1(x)))
        y = F.relu(self.bn2(self.conv2(y)))
        y = self.bn3(self.conv3(y))
        return F.relu(y + (x if self.downsample is None else self.downsample(x)))


class ResNet50TwoHead(TwoHeadGraspModel):
    """ResNet-50 (He et al.) as torchvision lays it out (``conv1``, ``bn1``, ``layer1.0.conv1`` ...) with the
    paper's two heads in place of its ``fc``."""

    backbone_head = ("fc.weight", "fc.bias")

    def __init__(self, *, in_channels: int = 3, input_px: int = 224):
        super().__init__(2048, input_px)
        self.conv1 = nn.Conv2d(in_channels, 64, 7, 2, padding=3, bias=False)
        self.bn1 = nn.BatchNorm2d(64)
        self.maxpool = nn.MaxPool2d(3, 2, padding=1)
        inputs = 64
        for i, (planes, blocks, stride) in enumerate(((64, 3, 1), (128, 4, 2), (256, 6, 2), (512, 3, 2)), 1):
            layer = []
            for b in range(blocks):
                layer.append(_Bottleneck(inputs, planes, stride if b == 0 else 1))
                inputs = planes * 4
            setattr(self, f"layer{i}", nn.Sequential(*layer))
        for m in self.modules():  # torchvision's initialisation
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")

    def pooled(self, x: torch.Tensor) -> torch.Tensor:
        x = self.maxpool(F.relu(self.bn1(self.conv1(x))))
        x = self.layer4(self.layer3(self.layer2(self.layer1(x))))
        return torch.flatten(F.adaptive_avg_pool2d(x, 1), 1)


ARCHS: dict[str, type[nn.Module]] = {"compact": GraspMapNet, "vgg16": VGG16TwoHead, "resnet50": ResNet50TwoHead}


def build(arch: str, config: Mapping[str, Any] | None = None) -> nn.Module:
    """The model ``arch`` of :data:`ARCHS` built with the keyword ``config``."""
    if arch not in ARCHS:
        raise UserError(f"--arch: unknown grasp-rectangle model '{arch}' (known: {', '.join(ARCHS)})")
    return ARCHS[arch](**dict(config or {}))


def load_backbone_state_dict(model: TwoHeadGraspModel, path: str | Path) -> int:
    """Load a user's torchvision-style VGG-16 or ResNet-50 state_dict (``torch.save(model.state_dict())``;
    read with ``weights_only=True``) into ``model``'s backbone; the two heads keep their initialisation and
    torchvision's own classifier in the file (``classifier.6``, ``fc``) is skipped. Every backbone tensor must
    be in the file with the same shape (batch-norm step counters may be left out, as torchvision's published files
    do), and the file must hold nothing else. Returns the tensors loaded."""
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise UserError(f"{path}: no such state_dict") from None
    except Exception as e:
        raise UserError(f"{path}: not a torch state_dict ({type(e).__name__})") from None
    if not isinstance(state, Mapping) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise UserError(f"{path}: not a state_dict (a mapping of names to tensors)")
    name = type(model).__name__
    theirs = {k: v for k, v in state.items() if k not in model.backbone_head}
    own = {k: v for k, v in model.state_dict().items() if not k.startswith(("angle_head.", "rect_head."))}
    missing = [k for k in own if k not in theirs and not k.endswith("num_batches_tracked")]  # older files lack it
    extra = [k for k in theirs if k not in own]
    if missing or extra:
        what = f"lacks {missing[0]}" if missing else f"has {extra[0]}, which {name}'s backbone has not"
        raise UserError(f"{path}: not a torchvision {name.removesuffix('TwoHead')} state_dict: it {what} "
                        f"({len(missing)} missing, {len(extra)} unexpected)")
    for k, tensor in theirs.items():
        if tuple(tensor.shape) != tuple(own[k].shape):
            raise UserError(f"{path}: {k} has shape {tuple(tensor.shape)}, {name} needs {tuple(own[k].shape)}")
    model.load_state_dict(theirs, strict=False)
    return len(theirs)


def parameter_count(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())
