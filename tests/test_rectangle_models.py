"""The grasp-rectangle models, their training, evaluation and predictor, on tiny synthetic Cornell folders."""

import json

import cv2
import numpy as np
import pytest
import torch

from drake_grasp.cli.main import main
from drake_grasp.errors import UserError
from drake_grasp.learning.data.cornell import PointCloud, write_cornell_image
from drake_grasp.learning.evaluation.rectangle_nets import evaluate
from drake_grasp.learning.models.rectangle_nets import (
    ARCHS,
    SIZE_UNIT_PX,
    GraspMapNet,
    ResNet50TwoHead,
    VGG16TwoHead,
    build,
    grconvnet_sized,
    load_backbone_state_dict,
    parameter_count,
)
from drake_grasp.learning.models.rectangle_predictor import InputGeometry, load_checkpoint, load_predictor
from drake_grasp.learning.training import mpcnn as mpcnn_training
from drake_grasp.learning.training.rectangle_nets import train
from drake_grasp.perception.rectangles import GraspRectangle, angle_to_bin, bin_to_angle, matches

BENCH_M, BAR_HEIGHT_M = 1.05, 0.03


@pytest.fixture(autouse=True, scope="module")
def one_thread():
    """One torch thread: on a machine busy with other work, two threads wait on each other for seconds."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _bar_scene(rng: np.random.Generator, theta: float, width: float) -> tuple[np.ndarray, np.ndarray, list]:
    """A 640x480 bench with one bar near the centre and three rectangles across it."""
    rgb = np.clip(rng.normal((150, 120, 90), 5, (480, 640, 3)), 0, 255).astype(np.uint8)
    depth = np.full((480, 640), BENCH_M, np.float32)
    cx, cy = 320 + rng.uniform(-30, 30), 240 + rng.uniform(-30, 30)
    bar = GraspRectangle(cx, cy, theta, 70.0, width)
    mask = np.zeros((480, 640), np.uint8)
    cv2.fillPoly(mask, [np.round(bar.corners()).astype(np.int32)], 1)
    rgb[mask > 0] = (40, 160, 220)
    depth[mask > 0] = BENCH_M - BAR_HEIGHT_M
    axis = bar.opening_axis
    rectangles = [GraspRectangle(cx + t * axis[0], cy + t * axis[1], theta + np.pi / 2, width + 10, 8.0)
                  for t in (-20.0, 0.0, 20.0)]
    return rgb, depth, rectangles


def _folder(root, *, images: int = 6, cloud: bool = False, seed: int = 3):
    """Images of three bars (object ids in z.txt), depth as a TIFF or (``cloud``) only as a PCD cloud."""
    root.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    lines = []
    for i in range(images):
        rgb, depth, rectangles = _bar_scene(rng, rng.uniform(-1.5, 1.5), 14.0 + 4 * (i % 3))
        if cloud:
            index = np.arange(0, 480 * 640, 2)  # every other pixel; the rest inpainted
            rows, cols = np.divmod(index, 640)
            xyz = np.column_stack([np.zeros(len(index)), np.zeros(len(index)), depth[rows, cols] * 1000.0])
            write_cornell_image(root, 10 + i, rgb, rectangles, cloud=PointCloud(xyz, np.zeros(len(index)), index))
        else:
            write_cornell_image(root, 10 + i, rgb, rectangles, depth=depth)
        lines.append(f"{10 + i} bar{i % 3} bar 1\n")
    (root / "z.txt").write_text("".join(lines))
    return root


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return _folder(tmp_path_factory.mktemp("cornell"))


@pytest.fixture(scope="module")
def checkpoint(folder, tmp_path_factory):
    out = tmp_path_factory.mktemp("model") / "compact.pt"
    fields = train(folder, out, epochs=1, batch=2)
    assert fields["train_images"] == 4 and fields["split"] == "object"  # one of three objects held out
    return out


def test_output_shapes_and_sizes():
    compact = GraspMapNet().eval()
    with torch.no_grad():
        assert compact(torch.zeros(1, 4, 224, 224)).shape == (1, 5, 112, 112)
        reference = grconvnet_sized()
        assert reference(torch.zeros(1, 4, 224, 224)).shape == (1, 5, 224, 224)
    assert 1.85e6 < parameter_count(reference) < 1.95e6  # GR-ConvNet's 1.9 M
    assert parameter_count(compact) < parameter_count(reference) / 5
    heads = 4096 * 24 + 24, 2048 * 24 + 24
    # torchvision's VGG-16 and ResNet-50 less their 1000-class layer, plus the paper's two heads
    for arch, backbone, head in (("vgg16", 138_357_544 - 4_097_000, heads[0]), ("resnet50", 25_557_032 - 2_049_000,
                                                                                 heads[1])):
        net = build(arch).eval()
        assert parameter_count(net) == backbone + head
        with torch.no_grad():
            assert net(torch.zeros(2, 3, 64, 64)).shape == (2, 24)
    assert set(ARCHS) == {"compact", "vgg16", "resnet50"}
    with pytest.raises(UserError, match="unknown grasp-rectangle model 'alexnet'"):
        build("alexnet")


def test_a_torchvision_style_state_dict_loads_and_a_wrong_one_is_refused(tmp_path):
    source = ResNet50TwoHead()
    theirs = {k: v for k, v in source.state_dict().items() if not k.startswith(("angle_head", "rect_head"))}
    assert {"conv1.weight", "bn1.running_var", "layer1.0.downsample.0.weight", "layer4.2.bn3.bias"} <= set(theirs)
    theirs |= {"fc.weight": torch.zeros(1000, 2048), "fc.bias": torch.zeros(1000)}  # torchvision's classifier
    torch.save(theirs, tmp_path / "resnet50.pth")
    target = ResNet50TwoHead()
    assert load_backbone_state_dict(target, tmp_path / "resnet50.pth") == len(theirs) - 2
    assert torch.equal(target.layer3[2].conv2.weight, source.layer3[2].conv2.weight)
    assert not torch.equal(target.angle_head.weight, source.angle_head.weight)  # the heads are not loaded

    torch.save({**theirs, "layer2.0.conv1.weight": torch.zeros(128, 64, 1, 1)}, tmp_path / "shape.pth")
    with pytest.raises(UserError, match=r"layer2.0.conv1.weight has shape \(128, 64, 1, 1\), ResNet50TwoHead needs "
                                        r"\(128, 256, 1, 1\)"):
        load_backbone_state_dict(target, tmp_path / "shape.pth")
    vgg = {"features.0.weight": torch.zeros(64, 3, 3, 3)}
    torch.save(vgg, tmp_path / "vgg.pth")
    with pytest.raises(UserError, match="not a torchvision ResNet50 state_dict: it lacks conv1.weight"):
        load_backbone_state_dict(target, tmp_path / "vgg.pth")
    (tmp_path / "junk.pth").write_bytes(b"not a file torch reads")
    with pytest.raises(UserError, match="junk.pth: not a torch state_dict"):
        load_backbone_state_dict(target, tmp_path / "junk.pth")
    assert {"features.28.weight", "classifier.0.weight", "classifier.3.bias"} <= set(VGG16TwoHead().state_dict())


def test_decoding_a_synthetic_quality_map():
    net = GraspMapNet()
    maps = torch.zeros(5, 112, 112)
    maps[0] = -10.0
    maps[0, 38:43, 58:63] = 10.0  # the best grasp, centred on cell (40, 60)
    maps[0, 90, 20] = 2.0  # a weaker one
    maps[1], maps[2] = np.cos(2 * 0.5), np.sin(2 * 0.5)
    maps[3], maps[4] = 20.0 / SIZE_UNIT_PX, 8.0 / SIZE_UNIT_PX
    (best, score), (second, weaker) = net.decode(maps, top_k=2)
    assert (best.x, best.y) == pytest.approx((120.5, 80.5))  # cell (i, j) is the input point (2j + 0.5, 2i + 0.5)
    assert best.theta == pytest.approx(0.5, abs=1e-6) and best.opening == pytest.approx(20, abs=1e-4)
    assert best.jaw == pytest.approx(8, abs=1e-4) and score > weaker
    assert (second.x, second.y) == pytest.approx((40.5, 180.5))
    assert len(net.decode(maps, top_k=2, min_score=0.5)) == 1
    maps[0] = -10.0
    maps[0, 110:, 110:] = 10.0  # a maximum in the corner
    assert net.decode(maps)[0][0].x == pytest.approx(2 * 111 + 0.5, abs=1.0)

    truth = GraspRectangle(100.0, 70.0, -1.2, 30.0, 10.0)  # encoding then decoding gives the rectangle back
    targets = net.encode([truth], 224)
    logits = torch.from_numpy(np.concatenate([targets["quality"][None] * 20.0 - 10.0, targets["maps"]]))
    (found, _), = net.decode(logits.float())
    assert matches(found, truth) and abs(found.x - truth.x) <= 1 and abs(found.y - truth.y) <= 1

    vgg_like = build("resnet50")  # the two heads: the likeliest class's centre with the regressed box
    output = torch.zeros(24)
    output[angle_to_bin(0.3)] = 5.0
    output[20:] = torch.tensor([5.0, 4.0, 2.0, 1.0])  # tenths of the 224 input
    (rectangle, probability), = vgg_like.decode(output)
    assert rectangle.theta == pytest.approx(bin_to_angle(angle_to_bin(0.3)))
    assert (rectangle.x, rectangle.y, rectangle.opening) == pytest.approx((112.0, 89.6, 44.8))
    assert probability > 0.8


def test_a_few_steps_reduce_the_loss():
    torch.manual_seed(0)
    net = GraspMapNet()
    rng = np.random.default_rng(0)
    inputs, targets = [], []
    for theta in (0.3, -1.0):
        rgb, depth, rectangles = _bar_scene(rng, theta, 16.0)
        geometry = InputGeometry(64, 64, "rgbh", (0.5, 0.5, 0.5, 0.0), (0.25, 0.25, 0.25, 1.0))
        matrix = geometry.matrix(rgb.shape[:2])
        inputs.append(geometry.normalise(*geometry.warp(rgb, depth, matrix)))
        targets.append(net.encode([r.transformed(matrix) for r in rectangles], 64))
    x = torch.from_numpy(np.stack(inputs))
    batch = {k: torch.from_numpy(np.stack([t[k] for t in targets])) for k in targets[0]}
    step = torch.optim.Adam(net.parameters(), lr=3e-3)
    losses = []
    for _ in range(25):
        loss, parts = net.loss(net(x), batch)
        step.zero_grad()
        loss.backward()
        step.step()
        losses.append(loss.item())
    assert set(parts) == {"quality", "regression"} and losses[-1] < 0.5 * losses[0]


def test_training_checkpoints_resume_and_the_predictor(folder, checkpoint, tmp_path):
    state = load_checkpoint(checkpoint)  # weights only
    assert state["epoch"] == 1 and state["arch"] == "compact" and state["split"]["kind"] == "object"
    assert state["geometry"]["pixel_mm"] == 1.82 and state["data"][0]["folder"] == str(folder.resolve())
    assert state["data"][0]["images"] == 4 == len(state["trained_images"])  # the object-wise train side, by hash
    resumed = tmp_path / "resumed.pt"
    resumed.write_bytes(checkpoint.read_bytes())
    train(folder, resumed, epochs=2, batch=2, resume=True)
    assert load_checkpoint(resumed)["epoch"] == 2 and len(load_checkpoint(resumed)["history"]["loss"]) == 2
    assert (tmp_path / "resumed.curves.png").is_file()
    with pytest.raises(UserError, match="resume with the same"):
        train(folder, resumed, epochs=3, batch=2, resume=True, split="image")

    rgb, depth, _ = _bar_scene(np.random.default_rng(9), 0.2, 16.0)
    depth[:40] = np.nan  # no return
    found = load_predictor(checkpoint).predict(rgb, depth, focal_px=577.3, top_k=3)
    assert 1 <= len(found) <= 3 and all(isinstance(r, GraspRectangle) for r, _ in found)
    assert [s for _, s in found] == sorted((s for _, s in found), reverse=True)
    assert all(208 <= r.x <= 432 and 128 <= r.y <= 352 for r, _ in found)  # full-image pixels of the centre crop
    assert set(load_predictor(checkpoint).latency(rgb, depth, focal_px=577.3, repeats=2)) == {
        "prepare_ms_median", "forward_decode_ms_median"}
    with pytest.raises(ValueError, match="needs the camera's focal length"):
        load_predictor(checkpoint).predict(rgb, depth)

    (tmp_path / "bad.pt").write_bytes(b"garbage")
    with pytest.raises(UserError, match="bad.pt: not a drake-grasp grasp-rectangle checkpoint"):
        load_checkpoint(tmp_path / "bad.pt")
    torch.save({"format": "drake_grasp/mpcnn/1"}, tmp_path / "mpcnn.pt")
    with pytest.raises(UserError, match="format 'drake_grasp/mpcnn/1'"):
        load_checkpoint(tmp_path / "mpcnn.pt")


def test_a_paper_arch_trains_evaluates_and_predicts(folder, tmp_path):
    model = tmp_path / "resnet50.pt"
    fields = train(folder, model, arch="resnet50", epochs=1, batch=2)
    state = load_checkpoint(model)
    assert fields["optimizer"] == "sgd" and state["recipe"]["momentum"] == 0.9  # the paper's
    assert state["geometry"]["crop_px"] == 320 and state["geometry"]["channels"] == "rgd"
    assert evaluate(folder, model, split="image")["images"] == 1
    rgb, depth, _ = _bar_scene(np.random.default_rng(9), 0.2, 16.0)
    (rectangle, score), = load_predictor(model, top_k=1).predict(rgb, depth)
    assert isinstance(rectangle, GraspRectangle) and 0 < score <= 1
    with pytest.raises(UserError, match="--backbone loads a VGG-16 or ResNet-50 state_dict: not for --arch compact"):
        train(folder, tmp_path / "c.pt", backbone=tmp_path / "any.pth")


def test_evaluation_fields_on_both_splits(folder, checkpoint, tmp_path):
    fields = evaluate(folder, checkpoint, plots=tmp_path / "predictions.png")
    assert fields["split"] == "object" and fields["images"] == 2 == fields["object"]["images"]
    per_image = fields["object"]["per_image"]  # the headline figures are these images' own
    assert fields["accuracy"] == pytest.approx(np.mean([p["correct"] for p in per_image]))
    assert fields["mean_iou"] == pytest.approx(np.mean([p["iou"] for p in per_image]))
    assert fields["latency_ms"]["median"] > 0
    assert fields["object"]["seen_in_training"] == 0 and fields["image"]["images"] == 1
    assert len(per_image) == 2 and {"correct", "iou", "rectangle"} <= set(per_image[0])
    assert "all" not in fields  # a folder it trained on: its test sides only, unless told
    assert (tmp_path / "predictions.png").is_file() and len(list((tmp_path / "predictions").glob("*.png"))) == 3
    every = evaluate(folder, checkpoint, split="all")
    assert every["images"] == 6 and every["all"]["seen_in_training"] == 4  # every image, trained on or not


def test_provenance_is_by_content_not_by_path(folder, checkpoint, tmp_path):
    import shutil

    copy = tmp_path / "elsewhere"
    shutil.copytree(folder, copy)
    fields = evaluate(copy, checkpoint)  # the same images under another path: still known as trained on
    assert fields["trained_on_this_folder"] and fields["split"] == "object" and "all" not in fields
    assert evaluate(copy, checkpoint, split="all")["all"]["seen_in_training"] == 4
    fresh = _folder(tmp_path / "fresh", images=3, seed=11)  # images it never saw: scored whole by default
    fields = evaluate(fresh, checkpoint)
    assert not fields["trained_on_this_folder"] and fields["split"] == "all" and fields["images"] == 3
    assert fields["all"]["seen_in_training"] == 0


def test_a_window_in_millimetres_sees_any_camera_at_one_scale():
    geometry = InputGeometry(224, 224, "rgbh", (0.5,) * 4, (0.25,) * 4, reference="surface", pixel_mm=1.82)
    depth = np.full((480, 640), 1.05, np.float32)
    assert geometry.image_pixel_mm(depth, 577.3) == pytest.approx(1.819, abs=1e-3)
    near = np.full((480, 640), 0.6, np.float32)  # nearer, or a longer focal length: a wider window of pixels
    assert geometry.crop_of(geometry.image_pixel_mm(near, 577.3)) == pytest.approx(224 * 1.05 / 0.6, rel=1e-3)
    assert geometry.crop_of(geometry.image_pixel_mm(depth, 2 * 577.3)) == pytest.approx(2 * 224, rel=2e-3)
    depth[200:280, 280:360] = 0.9  # an object at the centre does not move the scale: the median is the surface
    assert geometry.image_pixel_mm(depth, 577.3) == pytest.approx(1.819, abs=1e-3)
    with pytest.raises(ValueError, match="no depth"):
        geometry.image_pixel_mm(np.full((480, 640), np.nan, np.float32), 577.3)
    # one bar seen by two cameras, the second twice the focal length: the same input
    rgb, bar_depth, rectangles = _bar_scene(np.random.default_rng(4), 0.4, 16.0)
    big_rgb = cv2.resize(rgb, (1280, 960), interpolation=cv2.INTER_NEAREST)
    big_depth = cv2.resize(bar_depth, (1280, 960), interpolation=cv2.INTER_NEAREST)
    a = geometry.matrix(rgb.shape[:2], image_pixel_mm=geometry.image_pixel_mm(bar_depth, 577.3))
    b = geometry.matrix(big_rgb.shape[:2], image_pixel_mm=geometry.image_pixel_mm(big_depth, 2 * 577.3))
    x_a = geometry.normalise(*geometry.warp(rgb, bar_depth, a))
    x_b = geometry.normalise(*geometry.warp(big_rgb, big_depth, b))
    assert np.mean(np.abs(x_a - x_b) < 0.05) > 0.97
    r_a, r_b = rectangles[1].transformed(a), GraspRectangle(
        2 * rectangles[1].x + 0.5, 2 * rectangles[1].y + 0.5, rectangles[1].theta, 2 * rectangles[1].opening,
        2 * rectangles[1].jaw).transformed(b)
    assert (r_a.x, r_a.y, r_a.opening) == pytest.approx((r_b.x, r_b.y, r_b.opening), abs=0.6)


def test_a_folders_camera_file_gives_its_focal_length(folder, tmp_path):
    from drake_grasp.learning.data.cornell import CORNELL_FOCAL_PX, find_cornell

    assert {im.focal_px for im in find_cornell(folder)} == {CORNELL_FOCAL_PX}  # none: Cornell's Kinect
    own = _folder(tmp_path / "own", images=2)
    (own / "camera.yaml").write_text("width: 640\nheight: 480\nfx: 600\nfy: 600\ncx: 319.5\ncy: 239.5\n")
    assert {im.focal_px for im in find_cornell(own)} == {600.0}
    (own / "camera.yaml").write_text("width: 640\nheight: 480\nfx: -1\nfy: 600\ncx: 319.5\ncy: 239.5\n")
    with pytest.raises(UserError, match="camera.yaml: fx and fy must be positive"):
        find_cornell(own)


def test_a_folder_of_clouds_without_depth_images_is_scored(checkpoint, tmp_path):
    clouds = _folder(tmp_path / "clouds", images=3, cloud=True, seed=5)  # images it never trained on
    assert not list(clouds.glob("*d.tiff"))
    fields = evaluate(clouds, checkpoint)  # a folder it never trained on: every image
    assert fields["split"] == "all" and fields["images"] == 3 and "object" not in fields
    fields = evaluate(clouds, checkpoint, split="image")
    assert fields["split"] == "image" and fields["images"] == 1
    (clouds / "z.txt").unlink()  # no object ids
    with pytest.raises(UserError, match="no object id"):
        evaluate(clouds, checkpoint, split="object")


def test_command_line(folder, checkpoint, tmp_path, capsys):
    model = tmp_path / "cli.pt"
    assert main(["train", "grasp-rectangle", "--data", str(folder), "--epochs", "1", "--batch", "2",
                 "--optimizer", "sgd", "--out", str(model)]) == 0
    assert load_checkpoint(model)["recipe"]["optimizer"] == "sgd"
    out = tmp_path / "evaluation"
    assert main(["evaluate", "grasp-rectangle", "--data", str(folder), "--checkpoint", str(model), "--split",
                 "object", "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["images"] == 2 and {"accuracy", "mean_iou"} <= set(report) and "median" in report["latency_ms"]
    assert "rectangle-metric accuracy" in (out / "report.md").read_text()

    rgb_path, depth_path = folder / "pcd0010r.png", folder / "pcd0010d.tiff"
    (tmp_path / "camera.yaml").write_text("width: 640\nheight: 480\nfx: 577.3\nfy: 577.3\ncx: 319.5\ncy: 239.5\n")
    capsys.readouterr()
    assert main(["perceive", "--method", "grasp-rectangle", "--checkpoint", str(checkpoint), "--rgb", str(rgb_path),
                 "--depth", str(depth_path), "--camera", str(tmp_path / "camera.yaml"), "--annotate",
                 str(tmp_path / "annotated.png")]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert isinstance(printed["valid"], bool) and (tmp_path / "annotated.png").is_file()
    for r in printed["rectangles"]:
        assert set(r) == {"x", "y", "theta", "w", "h", "score"}

    assert main(["train", "grasp-rectangle", "--data", str(folder), "--arch", "alexnet", "--out", str(model)]) == 2
    assert capsys.readouterr().err.startswith("error: --arch: unknown grasp-rectangle model 'alexnet'")
    assert main(["evaluate", "pose-class", "--data", str(folder), "--split", "image"]) == 2
    assert "error: --split: evaluate pose-class has no such option" in capsys.readouterr().err
    with pytest.raises(UserError, match="MPCNN only"):
        mpcnn_training.train(folder, tmp_path / "m.pt", arch="compact")


def test_heights_are_measured_from_the_fitted_surface_so_a_clouds_range_reads_flat():
    from drake_grasp.learning.models.rectangle_predictor import InputGeometry

    rows, cols = np.mgrid[0:224, 0:224].astype(np.float32)
    x, y = (cols - 40.0) / 577.0, (rows - 10.0) / 577.0  # a window off the image's centre, as the bench's is
    z = np.full((224, 224), 1.05, np.float32)
    z[90:130, 100:140] -= 0.03  # a 3 cm tall box
    range_depth = z * np.sqrt(1 + x * x + y * y)  # what a loader taking each point's range reads
    colour = np.zeros((224, 224, 3), np.float32)
    box, floor = (slice(95, 125), slice(105, 135)), (slice(0, 40), slice(0, 224))
    for depth in (z, range_depth):
        surface = InputGeometry(224, 224, "rgbh", (0.0,) * 4, (1.0,) * 4, reference="surface")
        height = surface.normalise(colour, depth)[3] * surface.depth_scale_m
        assert np.abs(height[floor]).max() < 0.004 and abs(np.median(height[box]) - 0.03) < 0.004
    median = InputGeometry(224, 224, "rgbh", (0.0,) * 4, (1.0,) * 4, reference="median")
    assert np.abs(median.normalise(colour, range_depth)[3][floor] * median.depth_scale_m).max() > 0.01  # the bowl
