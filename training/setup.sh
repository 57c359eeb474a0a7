#!/usr/bin/env bash
# Installs the pinned Python dependencies of the nngtl training code.
# Run from the repository root or from training/.
set -euo pipefail
cd "$(dirname "$0")"
pip install -r requirements.txt
