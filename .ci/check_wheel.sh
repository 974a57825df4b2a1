#!/usr/bin/env bash
# The wheel holds abc_env/ and its dist-info only (with LICENSE and py.typed), and installs
# beside a distribution that ships top-level `agents` and `train` packages: both import,
# and uninstalling either leaves the other working.
# Usage: .ci/check_wheel.sh [WHEEL]   (default: build one with .ci/build_wheel.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
wheel="${1:-$(.ci/build_wheel.sh | tail -1)}"
python .ci/wheel_contents.py "$wheel"

work="$(mktemp -d)"
# numba (a core dependency) caches compiled kernels beside the installed modules, and pip
# uninstall leaves those files: keep them out of site-packages, so that "abc_env is gone
# after uninstalling it" checks the distribution, not numba's cache.
export NUMBA_CACHE_DIR="$work/numba-cache"
trap 'rm -rf "$work"' EXIT
# The other distribution: top-level agents/ and train/ (as openai-agents ships `agents`).
mkdir -p "$work/other/agents" "$work/other/train"
echo 'OWNER = "other"' >"$work/other/agents/__init__.py"
echo 'OWNER = "other"' >"$work/other/train/__init__.py"
cat >"$work/other/pyproject.toml" <<'TOML'
[build-system]
requires = ["setuptools>=77"]
build-backend = "setuptools.build_meta"
[project]
name = "other-agents-train"
version = "1.0"
[tool.setuptools]
packages = ["agents", "train"]
TOML
python -m build --wheel --outdir "$work/dist" "$work/other" >"$work/build-other.log" 2>&1 \
    || { cat "$work/build-other.log"; exit 1; }

python -m venv "$work/venv"
py="$work/venv/bin/python"
wheel="$(realpath "$wheel")"
cd "$work"  # not the checkout: its abc_env/ folder would shadow the installed package
"$py" -m pip install --quiet --no-compile "$wheel" "$work"/dist/other_agents_train-*.whl 2>&1 \
    | { grep -v "^WARNING: Location" || true; }
both='import agents, train, abc_env, abc_env.agents, abc_env.train
assert agents.OWNER == train.OWNER == "other", (agents, train)
from abc_env.agents import GreedyPolicy
env = abc_env.parallel_env("paper_o4", 2); env.reset(seed=0)
print("both import:", agents.__file__, abc_env.agents.__file__)'
ours='import abc_env, abc_env.agents, abc_env.train
from abc_env.agents import GreedyPolicy
env = abc_env.parallel_env("paper_o4", 2); env.reset(seed=0)
try:
    import agents
except ImportError:
    print("abc_env works alone")
else:
    raise SystemExit(f"a top-level agents package is left: {agents.__file__}")'
theirs='import agents, train
assert agents.OWNER == train.OWNER == "other"
try:
    import abc_env
except ImportError:
    print("the other distribution works alone")
else:
    raise SystemExit(f"abc_env is left: {abc_env.__file__}")'
"$py" -c "$both"
"$py" -m pip uninstall --quiet -y other-agents-train
"$py" -c "$ours"
"$py" -m pip install --quiet "$work"/dist/other_agents_train-*.whl
"$py" -c "$both"
"$py" -m pip uninstall --quiet -y abc_env
"$py" -c "$theirs"
echo "check_wheel: ok"
