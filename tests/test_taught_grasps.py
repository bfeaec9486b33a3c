"""Taught-grasp files: exact save/load round trip and one-line errors naming the file and the field."""

import re
from dataclasses import replace

import numpy as np
import pytest
import yaml
from pydrake.math import RigidTransform, RollPitchYaw

from drake_grasp.errors import UserError
from drake_grasp.grasping.taught import (
    TaughtGrasp,
    default_grasp_path,
    load_taught_grasp,
    load_taught_grasps,
    save_taught_grasp,
)
from drake_grasp.grasping.transforms import homogeneous

X_OG = RigidTransform(RollPitchYaw(np.radians([17.3, -62.1, 151.9])), [0.0123456789, -0.1 / 3, 0.2 + 1e-17])
GRASP = TaughtGrasp(object="wrench", grasp="top", arm="right", X_OG=X_OG, vision_method="color-markers",
                    taught_at="2025-01-31T12:00:00+00:00", scenario="pr2_workspace", note="handle, near the jaw")


def assert_same(a: TaughtGrasp, b: TaughtGrasp) -> None:
    """Field by field: RigidTransform has no value equality, so compare its matrix exactly."""
    assert np.array_equal(homogeneous(a.X_OG), homogeneous(b.X_OG))
    assert replace(a, X_OG=b.X_OG) == b


@pytest.mark.parametrize("rpy_deg", [[17.3, -62.1, 151.9], [0, 90, 0], [180, -90, 45], [-179.9, 0.1, -180]])
def test_save_load_round_trip_is_exact(tmp_path, rpy_deg):
    grasp = replace(GRASP, X_OG=RigidTransform(RollPitchYaw(np.radians(rpy_deg)), X_OG.translation()))
    path = save_taught_grasp(grasp, default_grasp_path(tmp_path, "wrench", "top", "right"))
    assert path == tmp_path / "wrench_top_right.yaml"
    assert_same(load_taught_grasp(path), grasp)
    data = yaml.safe_load(path.read_text())
    assert (data["schema"], data["version"]) == ("drake_grasp/taught_grasp", 1)
    assert list(data["X_OG"]) == ["xyz", "rpy_deg", "matrix"]
    del data["X_OG"]["matrix"]  # xyz + rpy_deg alone give the same pose
    path.write_text(yaml.safe_dump(data))
    assert np.max(np.abs(homogeneous(load_taught_grasp(path).X_OG) - homogeneous(grasp.X_OG))) < 1e-12


def test_matrix_alone_defaults_and_an_unquoted_timestamp_load(tmp_path):
    path = tmp_path / "book_side_left.yaml"
    path.write_text(f"""schema: drake_grasp/taught_grasp
version: 1
object: book
grasp: side
arm: left
vision_method: homography
taught_at: 2025-01-31T12:00:00Z
X_OG:
  matrix: {homogeneous(X_OG).tolist()}
""")
    grasp = load_taught_grasp(path)
    assert_same(grasp, TaughtGrasp("book", "side", "left", X_OG, "homography", "2025-01-31T12:00:00+00:00"))
    assert grasp.robot == "pr2"


def test_save_refuses_an_invalid_grasp(tmp_path):
    path = tmp_path / "g.yaml"
    with pytest.raises(UserError, match="field 'grasp'"):
        save_taught_grasp(replace(GRASP, grasp="diagonal"), path)
    assert not path.exists()


def test_the_error_of_a_bad_enum_reads_exactly(tmp_path):
    path = save_taught_grasp(GRASP, tmp_path / "wrench_top_right.yaml")
    path.write_text(path.read_text().replace("grasp: top", "grasp: diagonal"))
    with pytest.raises(UserError) as e:
        load_taught_grasp(path)
    assert str(e.value) == f"{path}: field 'grasp': must be 'top' or 'side' (got 'diagonal')"


def _set(*keys, value):
    def edit(data):
        *parents, last = keys
        for key in parents:
            data = data[key]
        data[last] = value
    return edit


def _delete(*keys):
    def edit(data):
        *parents, last = keys
        for key in parents:
            data = data[key]
        del data[last]
    return edit


MATRIX = homogeneous(X_OG).tolist()

BAD_DATA = {
    "wrong schema": (_set("schema", value="drake_grasp/scenario"), "schema"),
    "missing schema": (_delete("schema"), "schema"),
    "wrong version": (_set("version", value=2), "version"),
    "version as text": (_set("version", value="1"), "version"),
    "missing arm": (_delete("arm"), "arm"),
    "missing X_OG": (_delete("X_OG"), "X_OG"),
    "unknown field": (_set("colour", value="red"), "colour"),
    "unknown pose field": (_set("X_OG", "quaternion", value=[1, 0, 0, 0]), "X_OG.quaternion"),
    "object not a string": (_set("object", value=3), "object"),
    "empty object": (_set("object", value=""), "object"),
    "note not a string": (_set("note", value=["a"]), "note"),
    "bad arm": (_set("arm", value="middle"), "arm"),
    "bad vision method": (_set("vision_method", value="lidar"), "vision_method"),
    "taught_at not a time": (_set("taught_at", value="yesterday"), "taught_at"),
    "taught_at not UTC": (_set("taught_at", value="2025-01-31T12:00:00+02:00"), "taught_at"),
    "taught_at without a zone": (_set("taught_at", value="2025-01-31T12:00:00"), "taught_at"),
    "X_OG not a mapping": (_set("X_OG", value="identity"), "X_OG"),
    "X_OG empty": (_set("X_OG", value={}), "X_OG"),
    "xyz without rpy_deg": (_set("X_OG", value={"xyz": [0, 0, 0]}), "X_OG.rpy_deg"),
    "xyz of text": (_set("X_OG", "xyz", value=["a", 0, 0]), "X_OG.xyz"),
    "xyz too short": (_set("X_OG", "xyz", value=[0, 0]), "X_OG.xyz"),
    "xyz not finite": (_set("X_OG", "xyz", value=[float("nan"), 0, 0]), "X_OG.xyz"),
    "rpy_deg of booleans": (_set("X_OG", "rpy_deg", value=[True, 0, 0]), "X_OG.rpy_deg"),
    "matrix 3x4": (_set("X_OG", "matrix", value=MATRIX[:3]), "X_OG.matrix"),
    "matrix not a list": (_set("X_OG", "matrix", value="eye(4)"), "X_OG.matrix"),
    "matrix scaled": (_set("X_OG", "matrix", value=np.diag([2.0, 1, 1, 1]).tolist()), "X_OG.matrix"),
    "matrix a reflection": (_set("X_OG", "matrix", value=np.diag([1.0, 1, -1, 1]).tolist()), "X_OG.matrix"),
    "matrix bottom row": (_set("X_OG", "matrix", value=MATRIX[:3] + [[0, 0, 1, 1]]), "X_OG.matrix"),
    "rpy_deg disagrees": (_set("X_OG", "rpy_deg", value=[18.3, -62.1, 151.9]), "X_OG"),
    "xyz disagrees": (_set("X_OG", "xyz", value=[0.0123, -0.1 / 3, 0.2]), "X_OG"),
}


def assert_user_error(path, field: str | None) -> str:
    with pytest.raises(UserError) as e:
        load_taught_grasp(path)
    message = str(e.value)
    assert message.startswith(f"{path}: ") and "\n" not in message
    if field is not None:
        assert f"'{field}'" in message
    return message


@pytest.mark.parametrize("case", BAD_DATA)
def test_each_bad_field_is_a_one_line_error_naming_file_and_field(tmp_path, case):
    edit, field = BAD_DATA[case]
    path = save_taught_grasp(GRASP, tmp_path / "wrench_top_right.yaml")
    data = yaml.safe_load(path.read_text())
    edit(data)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    assert_user_error(path, field)


@pytest.mark.parametrize("text, words", [
    ("object: [wrench\n", "malformed YAML (line 2"),
    ("- wrench\n- top\n", "must be a YAML mapping (got list)"),
    ("", "must be a YAML mapping (got NoneType)"),
])
def test_a_file_that_is_not_a_taught_grasp_mapping(tmp_path, text, words):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    assert words in assert_user_error(path, None)


def test_unreadable_files(tmp_path):
    assert "cannot read" in assert_user_error(tmp_path / "absent.yaml", None)
    assert "cannot read" in assert_user_error(tmp_path, None)
    (tmp_path / "binary.yaml").write_bytes(b"\xff\xfe\x00")
    assert "not UTF-8" in assert_user_error(tmp_path / "binary.yaml", None)


def test_load_a_folder_of_grasps_keyed_by_object_grasp_and_arm(tmp_path):
    side = replace(GRASP, grasp="side", arm="left", vision_method="homography")
    for grasp in (GRASP, side):
        save_taught_grasp(grasp, default_grasp_path(tmp_path, grasp.object, grasp.grasp, grasp.arm))
    grasps = load_taught_grasps(tmp_path)
    assert sorted(grasps) == [("wrench", "side", "left"), ("wrench", "top", "right")]
    assert_same(grasps["wrench", "side", "left"], side)


def test_a_grasp_taught_twice_in_a_folder_is_an_error(tmp_path):
    first = save_taught_grasp(GRASP, tmp_path / "a.yaml")
    save_taught_grasp(replace(GRASP, note="again"), tmp_path / "b.yaml")
    message = f"b.yaml: top grasp of 'wrench' by the right arm is already taught in {first}"
    with pytest.raises(UserError, match=re.escape(message)):
        load_taught_grasps(tmp_path)
    with pytest.raises(UserError, match="no such folder"):
        load_taught_grasps(tmp_path / "absent")
