#!/usr/bin/env bash
# The paper's two grasp-rectangle networks (VGG-16 and ResNet-50 two-head models, sec. V-B) trained and scored on
# a rendered Cornell-format dataset: minutes on a CUDA GPU (mixed precision), far too slow on this project's CPUs.
#
#   DEVICE=cuda scripts/train_paper_archs.sh                 # a GPU machine: dataset, both models, Table II
#   DEVICE=cpu IMAGES=6 EPOCHS=1 BATCH=2 TRAIN_SPLIT=image EVAL_SPLIT=all scripts/train_paper_archs.sh
#                                                            # the CPU path on tiny data (a test runs it)
#
# Options (environment): DEVICE (cuda, auto or cpu; default cuda), IMAGES (dataset size; default 1200), OBJECTS
# (procedural shapes; default 240), SEED (4242), EPOCHS and BATCH (default: each arch's recipe), WORKERS (dataset
# rendering processes; 8), TRAIN_SPLIT (object or image; object), EVAL_SPLIT (object, image or all; object), OUT
# (out/paper-archs), DG (the command).
set -euo pipefail
DEVICE=${DEVICE:-cuda}
IMAGES=${IMAGES:-1200}
OBJECTS=${OBJECTS:-240}
SEED=${SEED:-4242}
WORKERS=${WORKERS:-8}
TRAIN_SPLIT=${TRAIN_SPLIT:-object}
EVAL_SPLIT=${EVAL_SPLIT:-object}
OUT=${OUT:-out/paper-archs}
DG=${DG:-drake-grasp}

$DG dataset grasp-rectangle --seed "$SEED" --images "$IMAGES" --objects "$OBJECTS" --workers "$WORKERS" \
    --resume --out "$OUT/dataset"
for arch in vgg16 resnet50; do
    start=$(date +%s)
    $DG train grasp-rectangle --data "$OUT/dataset" --arch "$arch" --split "$TRAIN_SPLIT" --device "$DEVICE" \
        ${EPOCHS:+--epochs "$EPOCHS"} ${BATCH:+--batch "$BATCH"} --out "$OUT/$arch.pt"
    echo "$arch: trained in $(( $(date +%s) - start )) s on $DEVICE"
    $DG evaluate grasp-rectangle --data "$OUT/dataset" --checkpoint "$OUT/$arch.pt" --split "$EVAL_SPLIT" \
        --device "$DEVICE" --out "$OUT/evaluate-$arch"
done
echo "Table II of the paper's archs: $OUT/evaluate-vgg16/report.md, $OUT/evaluate-resnet50/report.md"
