#!/usr/bin/env bash
# RLlib's ParallelPettingZooEnv plays our env to its end, in a venv of its own: ray[rllib]
# 2.61 pins gymnasium==1.2.2, which the main venv must not be downgraded to.
# torch first, exactly as .ci/run installs it (the CPU build on local disk), then the wheel
# with the rllib extra; the tests run from outside the checkout so the wheel is what runs.
# Usage: .ci/check_rllib.sh [WHEEL]
set -euo pipefail
cd "$(dirname "$0")/.."
repo="$(pwd)"
wheel="$(realpath "${1:-$(.ci/build_wheel.sh | tail -1)}")"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
python3 -m venv "$work/venv"
py="$work/venv/bin/python"
quiet() { "$@" 2>&1 | { grep -v "^WARNING: Location" || true; }; }
quiet "$py" -m pip install --quiet torch==2.13.0
quiet "$py" -m pip install --quiet "${wheel}[rllib]" "pytest>=8"
"$py" -c "import gymnasium, ray; print(f'rllib venv: ray {ray.__version__}, gymnasium {gymnasium.__version__}')"
cd "$work"
"$py" -m pytest -q -p no:cacheprovider --rootdir "$repo" "$repo/tests/rl/test_rllib_wrapper.py"
