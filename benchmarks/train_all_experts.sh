#!/usr/bin/env bash
# Train every expert in turn (each resumes from its checkpoint), logging to runs/experts/.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
mkdir -p runs/experts
# The shipped sets; AntGymnasium-v0 is the ant that was airl_wrappers/Ant-v0 when they were made.
for env in airl_wrappers/PointMazeTrain-v0 Swimmer-v5 HalfCheetah-v5 airl_wrappers/AntGymnasium-v0 Ant-v5; do
  "$PY" -m benchmarks.train_experts --env "$env" --seed "${SEED:-0}" \
    > "runs/experts/$(echo "$env" | tr / _).log" 2>&1
done
