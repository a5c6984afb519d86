"""Labels from a labelled point cloud onto a mesh, and refusal of a wrong cloud."""

from __future__ import annotations

import numpy as np
import pytest

from affsim import vocab
from affsim.importers import TransferConfig, load_transferred, transfer_labels
from affsim.objects import make_object


@pytest.fixture(scope="module")
def mug():
    obj = make_object("Mug", 0)
    # o.mesh concatenates the part meshes in order, so face labels follow the parts.
    true = np.concatenate(
        [
            np.repeat(obj.part_label_matrix[i : i + 1], len(p.mesh.faces), axis=0)
            for i, p in enumerate(obj.parts)
        ]
    )
    cloud = obj.sample_points(2048, np.random.default_rng(1))
    return obj, true, cloud


def _area_iou(mesh, predicted: np.ndarray, true: np.ndarray) -> float:
    area = mesh.area_faces
    return float(area[predicted & true].sum() / area[predicted | true].sum())


def test_own_cloud_transfers_with_high_iou(mug) -> None:
    obj, true, cloud = mug
    moved = transfer_labels(cloud.xyz, cloud.labels, obj.mesh)
    assert moved.chamfer < 0.03
    assert moved.face_labels.shape == (len(obj.mesh.faces), vocab.NUM_AFFORDANCES)
    for aff in vocab.category_affordances("Mug"):
        j = vocab.affordance_index(aff)
        assert _area_iou(obj.mesh, moved.face_labels[:, j], true[:, j]) > 0.9, aff
    # The returned transform takes the cloud onto the mesh in object coordinates.
    assert np.allclose(moved.transform, np.eye(4), atol=0.05)


def test_rotated_rescaled_cloud_is_aligned(mug) -> None:
    obj, true, cloud = mug
    y_up = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])
    # AffordanceNet-like: another frame, unit-sphere scale, soft labels.
    xyz = 7.0 * cloud.xyz @ y_up.T + 3.0
    moved = transfer_labels(xyz, cloud.labels.astype(np.float32) * 0.8, obj.mesh)
    j = vocab.affordance_index("grasp")
    assert _area_iou(obj.mesh, moved.face_labels[:, j], true[:, j]) > 0.9


def test_labels_as_file_key_mapping(mug) -> None:
    obj, true, cloud = mug
    keys = {"grasp": cloud.mask("grasp"), "pourable": cloud.mask("pour")}
    moved = transfer_labels(cloud.xyz, keys, obj.mesh)
    j = vocab.affordance_index("pour")
    assert _area_iou(obj.mesh, moved.face_labels[:, j], true[:, j]) > 0.9
    assert not moved.face_labels[:, vocab.affordance_index("contain")].any()


def test_cloud_of_another_category_is_refused(mug) -> None:
    obj, _, _ = mug
    knife = make_object("Knife", 0).sample_points(2048, np.random.default_rng(1))
    with pytest.raises(
        ValueError, match=r"do not match: chamfer distance 0\.\d+ .*threshold 0\.05"
    ):
        transfer_labels(knife.xyz, knife.labels, obj.mesh)


def test_load_transferred_builds_parts(mug) -> None:
    obj, _, cloud = mug
    out = load_transferred(
        obj.mesh, cloud.xyz, cloud.labels, category="Mug", units="m", collision="hull"
    )
    assert set(out.affordances) == set(obj.affordances)
    assert out.part("grasp").affordances == {"grasp"}
    assert out.part("contain+wrap_grasp").affordances == {"contain", "wrap_grasp"}
    assert out.bounds[0][2] == pytest.approx(0.0, abs=1e-9)
    assert out.params["transfer_chamfer"] < 0.03


def test_bad_inputs_are_explained(mug) -> None:
    obj, _, cloud = mug
    with pytest.raises(ValueError, match=r"labels must have shape \(2048, 18\)"):
        transfer_labels(cloud.xyz, cloud.labels[:, :5], obj.mesh)
    with pytest.raises(ValueError, match="max_chamfer must be positive"):
        TransferConfig(max_chamfer=0)
