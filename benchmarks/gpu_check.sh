#!/usr/bin/env bash
# The one prepared check for a CUDA machine: the warp backend's parity tests on the GPU, the env
# and training throughput at 1024/4096/8192 envs, then a gpu-preset Go1 HACL run (the fast recipe at 4096 envs,
# 512-256-128, up to 1500 iterations) for MINUTES minutes. Everything it prints also lands in $OUT (default gpu_check/).
#
#   pip install -e ".[gpu,dev]"        # or, offline: pip install --no-index --find-links WHEELS -e ".[gpu,dev]"
#   MINUTES=20 benchmarks/gpu_check.sh
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-gpu_check}
MINUTES=${MINUTES:-5}
mkdir -p "$OUT"
{ nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv; python -c "import torch, warp;
print('torch', torch.__version__, 'cuda', torch.cuda.is_available(), 'warp', warp.__version__)"; } | tee "$OUT/device.txt"
HACL_WARP_DEVICE=cuda python -m pytest -q -p no:cacheprovider tests/envs/test_warp_backend.py -k "not train" \
    | tee "$OUT/parity.txt"
python benchmarks/env_throughput.py --backend warp --warp-device cuda --envs 1024 4096 8192 --steps 100 \
    | tee "$OUT/env_throughput.txt"
python benchmarks/train_throughput.py --backend warp --device cuda --envs 1024 4096 8192 \
    | tee "$OUT/train_throughput.txt"
hacl train --preset gpu --iterations 1500 --max-minutes "$MINUTES" \
    --log-dir "$OUT/runs" --run-name go1_hacl_gpu_warp | tee "$OUT/train.txt"
