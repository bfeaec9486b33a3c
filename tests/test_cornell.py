"""Cornell folders: reading what other tools wrote, writing, RG-D, the input crop and augmentation, the splits."""

from pathlib import Path

import cv2
import numpy as np
import pytest

from drake_grasp.errors import UserError
from drake_grasp.learning.data.cornell import (
    INPUT_PX,
    CornellImage,
    PointCloud,
    augment,
    find_cornell,
    image_wise_split,
    object_wise_split,
    read_depth,
    read_object_ids,
    read_point_cloud,
    read_rectangles,
    read_rgb,
    rgd_image,
    to_input,
    write_cornell_image,
    write_depth_tiff,
)
from drake_grasp.perception.rectangles import GraspRectangle, angle_difference

CORNELL_HEADER = ("# .PCD v.7 - Point Cloud Data file format\nFIELDS x y z rgb index\nSIZE 4 4 4 4 4\nTYPE F F F F U\n"
                  "COUNT 1 1 1 1 1\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA ascii\n")


def _crlf(text: str) -> bytes:
    return text.replace("\n", "\r\n").encode()


def _colour_image() -> np.ndarray:
    rows, cols = np.mgrid[0:480, 0:640]
    return np.dstack([cols % 256, rows % 256, (rows + cols) % 256]).astype(np.uint8)


def _cornell_folder(root: Path) -> dict:
    """Two images as Cornell and other tools leave them: numbered subfolders, CRLF, trailing blanks, a NaN
    rectangle, one image without cneg and with a depth TIFF instead of a cloud, and a z.txt."""
    (root / "01").mkdir(parents=True)
    (root / "02").mkdir()
    rgb = _colour_image()
    cv2.imwrite(str(root / "01" / "pcd0100r.png"), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(root / "02" / "pcd0201r.png"), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    (root / "01" / "pcd0100cpos.txt").write_bytes(_crlf(
        "253 319.7  \n309 324\n307 350\n251 345.7\nNaN NaN\n300 300\n300 310\n290 310\n"
        "100 100\t\n140 100\n140 120\n100 120\n\n"))
    (root / "01" / "pcd0100cneg.txt").write_bytes(_crlf("10 10\n20 10\n20 15\n10 15\n"))
    (root / "02" / "pcd0201cpos.txt").write_text("200 200\n200 240\n210 240\n210 200\n")
    # the cloud covers rows 200-259, columns 300-379 with holes at rows 220-229, columns 320-329
    rows, cols = np.mgrid[200:260, 300:380]
    keep = ~((rows >= 220) & (rows < 230) & (cols >= 320) & (cols < 330))
    rows, cols = rows[keep], cols[keep]
    ranges_mm = 1000.0 + 2.0 * cols  # 1.6-1.76 m
    xyz = np.column_stack([ranges_mm * 0.6, ranges_mm * 0.0, ranges_mm * -0.8])  # |xyz| = range
    lines = [f"{x:.4f} {y:.4f} {z:.4f} 0 {r * 640 + c}" for (x, y, z), r, c in zip(xyz, rows, cols)]
    (root / "01" / "pcd0100.txt").write_bytes(_crlf(CORNELL_HEADER.format(n=len(lines)) + "\n".join(lines) + "\n"))
    depth = np.full((480, 640), 1.25, np.float32)
    write_depth_tiff(root / "02" / "pcd0201d.tiff", depth)
    (root / "z.txt").write_text("100 7 mug 2\n100 7 mug 2\n201 9 fork 3\n")
    return {"rgb": rgb, "rows": rows, "cols": cols, "ranges_m": ranges_mm / 1000}


def test_a_cornell_folder_from_other_tools_reads_back(tmp_path):
    made = _cornell_folder(tmp_path)
    first, second = find_cornell(tmp_path)
    assert (first.number, second.number) == (100, 201)
    assert len(first.positives) == 2 and len(first.negatives) == 1  # the NaN rectangle skipped
    r = first.positives[0]
    assert (r.x, r.y) == pytest.approx((280.0, 334.85))  # the corners' mean
    assert r.opening == pytest.approx(np.hypot(56, 4.3)) and r.jaw == pytest.approx(np.hypot(2, 26))
    assert r.theta == pytest.approx(np.arctan2(-4.3, 56))
    assert first.positives[1].opening == pytest.approx(40) and first.positives[1].jaw == pytest.approx(20)
    assert second.negatives == () and second.negatives_path is None and second.cloud_path is None
    assert (first.object_id, second.object_id) == ("7", "9")
    assert np.array_equal(read_rgb(first.rgb_path), made["rgb"])

    depth = read_depth(first)
    assert depth.shape == (480, 640) and depth.dtype == np.float32
    assert np.allclose(depth[made["rows"], made["cols"]], made["ranges_m"], atol=1e-5)
    hole = depth[220:230, 320:330]  # inpainted from the columns around it: 1 + 0.002 column m
    assert np.all(np.isfinite(hole)) and 1.0 + 0.002 * 319 < hole.mean() < 1.0 + 0.002 * 330
    assert np.all(np.isfinite(depth)) and depth.min() >= made["ranges_m"].min() - 1e-4
    assert np.all(read_depth(second) == np.float32(1.25))


def test_writing_a_cornell_image_reads_back(tmp_path):
    rectangles = [GraspRectangle(320.5, 240.25, 0.3, 50.0, 12.0), GraspRectangle(100, 80, -1.2, 20, 30)]
    cloud = PointCloud(xyz=np.array([[1000.0, 200.0, -300.5], [np.nan, np.nan, np.nan]]),
                       rgb=np.array([4.2108e06, 0.0]), index=np.array([640 * 479 + 639, 5]))
    write_cornell_image(tmp_path / "out", 12, _colour_image(), rectangles, rectangles[:1], cloud=cloud)
    (image,) = find_cornell(tmp_path)
    assert image.number == 12 and image.rgb_path.name == "pcd0012r.png" and image.object_id is None
    for back, sent in zip(image.positives + image.negatives, rectangles + rectangles[:1]):
        assert np.allclose([back.x, back.y, back.opening, back.jaw], [sent.x, sent.y, sent.opening, sent.jaw],
                           atol=2e-3)
        assert angle_difference(back.theta, sent.theta) < 1e-4
    back_cloud = read_point_cloud(image.cloud_path)
    assert np.allclose(back_cloud.xyz, cloud.xyz, equal_nan=True) and back_cloud.index.tolist() == [307199, 5]
    assert back_cloud.rgb[0] == pytest.approx(4.2108e06)
    depth = read_depth(image)
    assert depth[479, 639] == pytest.approx(np.linalg.norm([1.0, 0.2, -0.3005]), abs=1e-6)


def test_rgd_replaces_blue_with_depth_over_half_to_two_and_a_half_metres():
    rgb = np.full((1, 7, 3), [10, 20, 30], np.uint8)
    depth = np.array([[np.nan, 0.4, 0.5, 1.5, 2.5, 3.0, 1.0]])
    rgd = rgd_image(rgb, depth)
    assert rgd[0, :, 2].tolist() == [0, 0, 0, 128, 255, 255, 64]  # 127.5 and 63.75 rounded
    assert np.all(rgd[0, :, :2] == [10, 20]) and rgd.dtype == np.uint8
    with pytest.raises(ValueError, match="different sizes"):
        rgd_image(rgb, depth[:, :3])


def _mask_centroid(image):
    m = cv2.moments((image > 127).astype(np.uint8), binaryImage=True)
    return np.array([m["m10"] / m["m00"], m["m01"] / m["m00"]])


def test_the_centre_crop_and_augmentation_move_labels_with_the_image():
    image = np.zeros((480, 640), np.uint8)
    rectangle = GraspRectangle(350.0, 260.0, 0.5, 60.0, 20.0)
    cv2.fillPoly(image, [np.round(rectangle.corners()).astype(np.int32)], 255)
    centred, (moved,) = to_input(image, [GraspRectangle(319.5, 239.5, 0.2, 100.0, 10.0)])
    assert centred.shape == (INPUT_PX, INPUT_PX)
    assert (moved.x, moved.y, moved.opening) == pytest.approx(((INPUT_PX - 1) / 2, (INPUT_PX - 1) / 2, 70.0))
    crop, (label,) = to_input(image, [rectangle])
    assert np.allclose(_mask_centroid(crop), [label.x, label.y], atol=0.5)
    copies = [augment(image, [rectangle], np.random.default_rng(seed)) for seed in (3, 3, 4)]
    assert np.array_equal(copies[0][0], copies[1][0]) and copies[0][1] == copies[1][1]
    assert copies[0][1] != copies[2][1]
    for warped, (label,) in copies:
        assert np.allclose(_mask_centroid(warped), [label.x, label.y], atol=0.5)
        assert label.opening == pytest.approx(60.0 * 0.7) and label.jaw == pytest.approx(20.0 * 0.7)
    offsets = []
    for seed in range(40):  # the turn keeps the crop's centre: an unturned offset, shifted by <= 50 px
        _, (label,) = augment(image, [GraspRectangle(319.5, 239.5, 0, 10, 10)], np.random.default_rng(seed))
        offsets.append(np.hypot(label.x - 111.5, label.y - 111.5) / 0.7)
    assert max(offsets) <= 50 * np.sqrt(2) + 1e-6 and max(offsets) > 25


def _images(objects: list[str | None]) -> list[CornellImage]:
    path = Path("pcd0000cpos.txt")
    return [CornellImage(number=i, rgb_path=path, positives_path=path, negatives_path=None, cloud_path=None,
                         depth_path=None, positives=(), negatives=(), object_id=obj) for i, obj in enumerate(objects)]


def test_image_wise_and_object_wise_splits():
    images = _images(["a", "a", "a", "b", "b", "c", "c", "c", "d", "e"])
    train, test = image_wise_split(images, np.random.default_rng(0), test_fraction=0.2)
    assert len(test) == 2 and len(train) == 8
    assert sorted(im.number for im in train + test) == list(range(10))
    assert image_wise_split(images, np.random.default_rng(0), 0.2) == (train, test)
    assert {im.number for im in image_wise_split(images, np.random.default_rng(1), 0.5)[1]} != \
           {im.number for im in image_wise_split(images, np.random.default_rng(2), 0.5)[1]}
    for seed in range(10):
        train, test = object_wise_split(images, np.random.default_rng(seed), test_fraction=0.4)
        assert not {im.object_id for im in train} & {im.object_id for im in test}
        assert len({im.object_id for im in test}) == 2 and len(train) + len(test) == 10
    with pytest.raises(UserError, match="image 0002 has no object id"):
        object_wise_split(_images(["a", "b", None]), np.random.default_rng(0))
    with pytest.raises(UserError, match="1 objects cannot be split"):
        object_wise_split(_images(["a", "a"]), np.random.default_rng(0))


def test_object_ids_given_by_the_caller(tmp_path):
    _cornell_folder(tmp_path)
    (tmp_path / "z.txt").unlink()
    assert [im.object_id for im in find_cornell(tmp_path)] == [None, None]
    assert [im.object_id for im in find_cornell(tmp_path, {100: "mug", 201: "fork"})] == ["mug", "fork"]
    (tmp_path / "objects.txt").write_text("100 mug\n201 fork\n")
    assert [im.object_id for im in find_cornell(tmp_path, tmp_path / "objects.txt")] == ["mug", "fork"]


@pytest.mark.parametrize("name, text, message", [
    ("pcd0100cpos.txt", "1 2\n3 4 5\n", r"pcd0100cpos.txt: line 2: expected a corner 'x y', got '3 4 5'"),
    ("pcd0100cpos.txt", "1 2\nx 4\n", r"pcd0100cpos.txt: line 2: expected a corner"),
    ("pcd0100cpos.txt", "1 2\n3 4\n5 6\n7 8\n9 9\n", r"pcd0100cpos.txt: 5 corner lines, not four a rectangle"),
    ("pcd0100cpos.txt", "1 2\ninf 4\n5 6\n7 8\n", r"pcd0100cpos.txt: line 2: an infinite corner"),
    ("pcd0100.txt", CORNELL_HEADER.format(n=2) + "1 2 3 0 5\n1 2 0 7\n", r"pcd0100.txt: line 12: expected 5 numbers"),
    ("pcd0100.txt", CORNELL_HEADER.format(n=3) + "1 2 3 0 5\n", r"pcd0100.txt: POINTS 3 but 1 point lines"),
    ("pcd0100.txt", CORNELL_HEADER.format(n=1) + "1 2 3 0 307200\n", r"pcd0100.txt: line 11: index 307200 is not"),
    ("pcd0100.txt", CORNELL_HEADER.replace("ascii", "binary").format(n=1), r"pcd0100.txt: line 10: DATA binary"),
    ("pcd0100.txt", "FIELDS x y z\nDATA ascii\n1 2 3\n", r"pcd0100.txt: FIELDS x y z lacks index"),
    ("pcd0100.txt", "FIELDS x y z index\nSTUFF 3\nDATA ascii\n", r"pcd0100.txt: line 2: 'STUFF' is not a PCD"),
    ("z.txt", "100 1 mug\n100 2 mug\n", r"z.txt: line 2: image 100 is object 2 here but 1 above"),
    ("z.txt", "mug 1\n", r"z.txt: line 1: expected 'image-number object-id"),
])
def test_malformed_files_name_the_file_and_line(tmp_path, name, text, message):
    path = tmp_path / name
    path.write_bytes(_crlf(text))
    reader = {"pcd0100cpos.txt": read_rectangles, "pcd0100.txt": read_point_cloud, "z.txt": read_object_ids}[name]
    with pytest.raises(UserError, match=message):
        reader(path)


def test_malformed_folders_name_the_file(tmp_path):
    with pytest.raises(UserError, match="no Cornell images"):
        find_cornell(tmp_path)
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "pcd0005cpos.txt").write_text("1 2\n3 4\n5 6\n7 8\n")
    with pytest.raises(UserError, match=r"pcd0005cpos.txt: no pcd0005r.png below "):
        find_cornell(tmp_path)
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "pcd0005cpos.txt").write_text("1 2\n3 4\n5 6\n7 8\n")
    with pytest.raises(UserError, match=r"b/pcd0005cpos.txt: image 0005's cpos.txt file is also .*a/pcd0005cpos"):
        find_cornell(tmp_path)
    (tmp_path / "b" / "pcd0005cpos.txt").unlink()
    (tmp_path / "a" / "pcd0005r.png").write_bytes(b"not a png")
    (image,) = find_cornell(tmp_path)
    with pytest.raises(UserError, match=r"pcd0005r.png: not an image"):
        read_rgb(image.rgb_path)
    with pytest.raises(UserError, match=r"pcd0005r.png: image 0005 has neither a depth TIFF nor a point cloud"):
        read_depth(image)


def test_an_organised_cloud_in_metres_without_index_reads_as_depth(tmp_path):
    """Another tool's cloud: PCL/Open3D's organised 640x480 layout, NaN where no return, in metres."""
    from drake_grasp.learning.data.cornell import depth_from_cloud, read_point_cloud

    depth = np.full((480, 640), 0.8)
    depth[100:200, 300:400] = 0.75
    depth[0, :5] = np.nan
    v, u = np.mgrid[0:480, 0:640]
    xyz = np.dstack([(u - 319.5) * depth / 550.0, (v - 239.5) * depth / 550.0, depth]).reshape(-1, 3)
    lines = "\n".join(" ".join("nan" if not np.isfinite(c) else f"{c:.5f}" for c in p) for p in xyz)
    path = tmp_path / "pcd0001.txt"
    path.write_text("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 640\nHEIGHT 480\n"
                    f"POINTS {480 * 640}\nDATA ascii\n{lines}\n")
    cloud = read_point_cloud(path)
    assert len(cloud.index) == 480 * 640 - 5 and cloud.index[0] == 5
    found = depth_from_cloud(cloud)
    expected = np.linalg.norm(xyz, axis=1).reshape(480, 640)
    assert np.isnan(found[0, :5]).all() and np.allclose(found[1:], expected[1:], atol=1e-4)
