#!/usr/bin/env bash
# Trains StateNet then PathNet and exports both to ONNX:
#   training/train.sh --data DATA_DIR --out MODELS_DIR [--epochs-state E1] [--epochs-path E2] ...
# (the same options as `python -m nngtl_train.train --help`; run training/setup.sh once first).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
export PYTHONPATH="$here${PYTHONPATH:+:$PYTHONPATH}"
exec python3 -m nngtl_train.train "$@"
