#!/usr/bin/env bash
# Train every shipped expert in turn (each resumes from its checkpoint), logging to
# runs/experts/. Each manifest entry records the command that made it; these are those.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
mkdir -p runs/experts
train() {  # KEY [flags]: one expert, its log named after the key
  "$PY" -m benchmarks.train_experts --env "$1" --seed "${SEED:-0}" "${@:2}" \
    > "runs/experts/$(echo "$1" | tr /: __).log" 2>&1
}
# Deterministic sets: the ones the package defaults were chosen on, and the earlier ant pair's.
for env in Pendulum-v1 airl_wrappers/PointMazeTrain-v0 airl_wrappers/AntGymnasium-v0; do
  train "$env"
done
# Sampled actions: envs that terminate (issue 13), the authors' ant, and the extra sets.
for env in CartPole-v1 Acrobot-v1 Hopper-v5 airl_wrappers/Ant-v0 Pendulum-v1:sampled \
  airl_wrappers/PointMazeTrain-v0:sampled; do
  train "$env" --stochastic
done
# Entropy-regularised experts whose 100 episodes are too large to ship: their actors.
for env in HalfCheetah-v5 Swimmer-v5 Ant-v5 airl_wrappers/ValidationSwimmer-v0 \
  airl_wrappers/ValidationSwimmerShort-v0; do
  train "$env" --ship-expert
done
# The harder Table 2 row's expert (issue 14): HalfCheetah trained on to 1M steps.
train HalfCheetah-v5:strong --ship-expert --chunks 5
