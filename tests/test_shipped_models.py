"""Fresh-seed regressions of the shipped models, tied to the README's figures: each scored on a small dataset
rendered here from a seed no model trained on. A model that lost what the README claims fails them."""

from drake_grasp.learning.evaluation.rectangle_nets import evaluate
from drake_grasp.learning.models.rectangle_predictor import SHIPPED, load_checkpoint
from drake_grasp.pipelines.grasp_rectangle.dataset import run_dataset

FRESH_SEED = 880_001  # no shipped model's data came from it


def test_the_shipped_grasp_rectangle_model_never_saw_the_papers_objects_or_two_families():
    state = load_checkpoint(SHIPPED)
    assert "shipped" not in state["families"] and not {"ellipsoid", "tee"} & set(state["families"])
    assert len(state["families"]) == 8 and all(d["seed"] not in (None, FRESH_SEED) for d in state["data"])


def test_the_shipped_grasp_rectangle_model_on_a_fresh_seed(tmp_path):
    """README: 92 % on a fresh seed's 735 images (held-out instances and families alike). On 30 images a model
    at 92 % falls under 70 % about once in 2000 runs."""
    run_dataset(tmp_path, FRESH_SEED, limit=30, objects=40, check_every=10_000)
    fields = evaluate(tmp_path, SHIPPED)
    assert fields["split"] == "all" and fields["all"]["seen_in_training"] == 0
    assert fields["images"] >= 25 and fields["accuracy"] >= 0.7, fields["accuracy"]
