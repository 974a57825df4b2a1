#!/usr/bin/env bash
# On Python 3.10 and 3.13 (pyenv), a core-only install of the wheel (no extras: no torch, no
# matplotlib; numba is core) imports, resets an env, and runs `evaluate-agents --agents
# greedy` to the end (exit 0, records written). Usage: .ci/check_pythons.sh [WHEEL]
set -euo pipefail
cd "$(dirname "$0")/.."
wheel="$(realpath "${1:-$(.ci/build_wheel.sh | tail -1)}")"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"  # not the checkout: its abc_env/ folder would shadow the installed package
failed=()
for version in 3.10 3.13; do
    interpreter="$(ls -d "$HOME"/.pyenv/versions/"$version".*/bin/python | sort -V | tail -1)"
    start=$SECONDS
    "$interpreter" -m venv "$work/py$version"
    py="$work/py$version/bin/python"
    "$py" -m pip install --quiet --no-compile "$wheel" 2>&1 | { grep -v "^WARNING: Location" || true; }
    "$py" - <<'PY'
import importlib.util
import sys

import abc_env

for extra in ("torch", "matplotlib", "pygame", "stable_baselines3"):
    assert importlib.util.find_spec(extra) is None, f"{extra} is installed: not a core install"
assert importlib.util.find_spec("numba") is not None, "numba (a core dependency) is missing"
env = abc_env.parallel_env("paper_o4", 2)
observations, infos = env.reset(seed=0)
assert set(observations) == {"robot_0", "robot_1"}
print(f"python {sys.version.split()[0]}: abc_env {abc_env.__version__} imports and resets")
PY
    if "$work/py$version/bin/evaluate-agents" --agents greedy --runs 1 --robots 2 --quiet \
        --out "$work/out$version" && test -s "$work/out$version/runs.jsonl"; then
        echo "python $version: core install ok ($((SECONDS - start)) s)"
    else
        echo "python $version: evaluate-agents failed or wrote no records ($((SECONDS - start)) s)"
        failed+=("$version")
    fi
done
if ((${#failed[@]})); then
    echo "check_pythons: failed on python ${failed[*]}"
    exit 1
fi
