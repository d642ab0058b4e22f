#!/usr/bin/env bash
# Every table in docs/results.md, in order of cost. Each step skips finished runs and resumes
# the rest, so rerunning this continues where it stopped. Start it once per core:
#   bash benchmarks/run_tables.sh & bash benchmarks/run_tables.sh &
# the copies share each grid out, and whichever finishes a grid last writes its summary into
# docs/results/. Budgets are what 2 cores ran in one session (docs/results.md says which);
# the paper-sized runs are the scripts' defaults (drop --steps and friends).
# The work directories live under runs/, which a new machine lacks; a grid's finished runs come
# back from its published outputs with `python -m benchmarks.regrid docs/results/<dir>/<name>`,
# into the work directory they record (a line below that ran in one of its own names it).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
OUT=${OUT:-docs/results}
mkdir -p runs/benchmarks
log="runs/benchmarks/run_tables.$$.log"
# RUN_OUT=dir run ...: that step's summaries go to dir instead of $OUT.
# The tables before the issue-11 block were measured with the package's earlier
# discriminator defaults (observations standardised by the expert's statistics, no gradient
# penalty, 32 steps per rollout whatever its size); $OLD keeps them reproducible now that the
# defaults changed.
OLD="--obs-scaling expert --disc-grad-penalty 0 --disc-updates 32"
run() {
  echo "== $*" >> "$log"
  "$PY" -m "$@" --out "${RUN_OUT:-$OUT}" --no-progress >> "$log" 2>&1
}

run benchmarks.transfer $OLD --task pointmaze --seeds 5
# Pendulum: the paper has no settings; these are the best imitator of docs/results.md's search.
run benchmarks.imitation $OLD --env Pendulum-v1 --seeds 3 \
  --policy-reward g --entropy-weight 0.1 --g-hidden 32,32
# The maze again, on demonstrations from a soft-optimal (SAC, sampled actions) expert, as the
# MaxEnt derivation assumes; flock makes the second copy wait for the first one's expert.
soft=runs/soft_demos/airl_wrappers__PointMazeTrain-v0.npz
mkdir -p runs/soft_demos
flock runs/soft_demos/.lock bash -c "[ -f $soft ] || \"$PY\" -m benchmarks.train_experts \
  --env airl_wrappers/PointMazeTrain-v0 --algo sac --stochastic --steps 100000 \
  --workdir runs/experts/soft --out runs/soft_demos" >> "$log" 2>&1
run benchmarks.transfer $OLD --task pointmaze --seeds 3 --demos "$soft"
# MuJoCo: App. D's α and linear g; the policy is trained on g − α log π, as the authors' code
# does (TRPO made no progress on f on Pendulum).
run benchmarks.imitation $OLD --env HalfCheetah-v5 --seeds 3 --policy-reward g --steps 500000
run benchmarks.imitation $OLD --env Swimmer-v5 --seeds 3 --policy-reward g --steps 500000
# App. D's linear g learned nothing on Swimmer or HalfCheetah (docs/results.md); the 2x32 MLP
# g that imitated on Pendulum and the maze, on the same budgets. Own folder: the linear-g
# tables above stay as they were measured.
RUN_OUT="$OUT/mlp_g" run benchmarks.imitation $OLD --env Swimmer-v5 --seeds 3 --policy-reward g \
  --steps 500000 --g-hidden 32,32 --methods airl_state_only airl_state_action
RUN_OUT="$OUT/mlp_g" run benchmarks.imitation $OLD --env HalfCheetah-v5 --seeds 3 --policy-reward g \
  --steps 500000 --g-hidden 32,32 --methods airl_state_only airl_state_action
# The disabled ant at 0.3 of App. D's budget, batches of 5000 so that it still gets 60 TRPO
# updates per phase. Measured as --task ant (docs/results/transfer_ant.*) before that task became
# the authors' ant; the same pair is now --task ant-gymnasium, with outputs of that name.
run benchmarks.transfer $OLD --task ant-gymnasium --seeds 3 --steps 300000 --transfer-steps 300000 \
  --n-steps 5000 --policy-reward g --g-hidden 32,32
# The maze's state-only reward did not transfer. A fix is chosen on the validation maze (gaps at
# both ends), never on the test maze: an L2 penalty on g and h, 2 seeds per value...
for wd in 0 1e-3 1e-2 1e-1; do
  RUN_OUT="$OUT/maze_validation/wd$wd" run benchmarks.transfer $OLD --task pointmaze-validation \
    --seeds 2 --methods airl_state_only --disc-weight-decay "$wd"
done
# ...and the value with the best mean there (1e-2) is scored once on the test maze, every
# method with it.
RUN_OUT="$OUT/maze_wd" run benchmarks.transfer $OLD --task pointmaze --seeds 5 --disc-weight-decay 1e-2
# Ant-v5 imitation with the 2x32 g, at 300k steps and without the same-budget TRPO row: what
# the session's 2 cores had left.
run benchmarks.imitation $OLD --env Ant-v5 --seeds 3 --policy-reward g --steps 300000 --g-hidden 32,32 \
  --methods airl_state_only airl_state_action gail
# Issue 11: the discriminator chosen on two validation mazes (benchmarks/maze_sweep.py states
# the rule), stage 1 on seed 0, then the two best and stage 2 on seeds 0-1...
RUN_OUT="$OUT/maze_sweep/seed0_screen" run benchmarks.maze_sweep \
  --settings expert raw raw-ratio raw-gp raw-clip --seeds 1
RUN_OUT="$OUT/maze_sweep" run benchmarks.maze_sweep \
  --settings raw raw-ratio raw-r25 raw-gp1e-3 --seeds 2
# ...and the choice (raw observations, gradient penalty 1e-3; the package defaults since)
# scored once on the test maze, state-only first, the other methods after.
RUN_OUT="$OUT/maze_chosen" run benchmarks.transfer --task pointmaze --seeds 5 \
  --methods airl_state_only --obs-scaling none --disc-grad-penalty 0.001
# The package defaults inside SB3's default TRPO on Pendulum (issue 11's target: 3 seeds).
run benchmarks.defaults --env Pendulum-v1 --seeds 2 --steps 500000
# ...and on the shipped sampled set (SAC, sampled actions, 100 episodes), which E11 passed on
# selection seeds 12-15 (session 35) before these target seeds were run.
RUN_OUT="$OUT/session35/E11_target" run benchmarks.defaults --env Pendulum-v1 --seeds 3 \
  --steps 500000 --sampled-demos --workdir runs/s35/E11t
# Issue 14: Table 2 at the issue's budget (2M steps a run, 3 seeds), on the entropy-regularised
# experts' sampled sets (session 17), with the package's reward settings (g 2x32, policy reward
# g) and App. D's TRPO; seeds outermost, so a partial grid has every method of its first seeds.
# Each summary goes where docs/results.md links it: the session that finished its grid
# (Ant-v5's AIRL cells ran at session 24's absorbing defaults).
for env_out in HalfCheetah-v5:session17 Swimmer-v5:session22 Ant-v5:session25; do
  RUN_OUT="$OUT/${env_out#*:}" run benchmarks.imitation --env "${env_out%%:*}" --seeds 3 \
    --steps 2000000 --policy-reward g --g-hidden 32,32
done
# Table 2's Swimmer rows at the gradient penalty a held-out swimmer chose (session 40: λ = 0 on
# ValidationSwimmerShort-v0, for each AIRL reward), beside the default's rows; a recipe, not a
# default. The choice itself is docs/results.md's session 40 (the imitation benchmark on the
# two held-out bodies, 500k steps, seeds 0-2).
for variant in state_only:swimmer_N state_action:swimmer_sa_N; do
  RUN_OUT="$OUT/session40/${variant#*:}" run benchmarks.imitation --env Swimmer-v5 --seeds 3 \
    --steps 2000000 --policy-reward g --g-hidden 32,32 --methods "airl_${variant%%:*}" \
    --disc-grad-penalty 0.0 --workdir "runs/s40/${variant#*:}"
done
# Table 1's ant column on the authors' ant (issue 14): the oracle and random at 2M (session
# 25's grid; its AIRL cells predate the raw-terminal fix and are not rerun), then both AIRL
# rewards at the round-4 snapshot session 16's rule chose (rerun at the fix in session 31: 40k
# AIRL steps, 2M re-optimisation steps), then GAIL's policy trained 2M steps (session 29). The
# later grids adopt the first one's oracle and random runs, so the column has one scale.
ANT="--task ant --seeds 5 --steps 40000 --transfer-steps 2000000 --policy-reward g \
  --entropy-weight 0.1 --g-hidden 32,32 --obs-scaling bounds --disc-grad-penalty 0.001"
RUN_OUT="$OUT/session25" run benchmarks.transfer $ANT --methods oracle random
RUN_OUT="$OUT/session31/ant_R4" run benchmarks.transfer $ANT \
  --methods airl_state_only airl_state_action oracle random \
  --scale-from "$OUT/session25/transfer_ant" --workdir runs/s30/ant_fix
RUN_OUT="$OUT/session29" run benchmarks.transfer $ANT --methods gail oracle random \
  --gail-steps 2000000 --scale-from "$OUT/session25/transfer_ant"
# Table 1's ant state-only row since session 33: round 15 (150k AIRL steps), which the snapshot
# rule chose on the rear validation ant (session 32), scored once on the disabled ant.
RUN_OUT="$OUT/session32/ant_R15" run benchmarks.transfer ${ANT/--steps 40000/--steps 150000} \
  --methods airl_state_only --scale-from "$OUT/session25/transfer_ant" --workdir runs/s32/ant_R15
# The ant grids from $ANT's line to here saved the last round's reward: average_reward did not
# exist before session 33. A rerun skips their finished runs (and names them STALE); one that
# starts a run afresh saves the averaged reward unless --average-reward off is added to its line.
# Table 1's ant state-only row since session 34: the same command at the package default
# average_reward=True, so each seed's reward is the mean of its 15 rounds, which E9 chose over
# round 15 on the rear validation ant (session 33), scored once on the disabled ant (step 10).
# Its flags are round 15's, so it needs a work directory of its own.
RUN_OUT="$OUT/session33/ant_average" run benchmarks.transfer ${ANT/--steps 40000/--steps 150000} \
  --methods airl_state_only --scale-from "$OUT/session25/transfer_ant" --workdir runs/s33/ant_average
# ...and its state-action row at the same protocol (E12, session 35), so the two AIRL rows
# of the ant column differ only in the reward's form.
RUN_OUT="$OUT/session35/ant_average_sa" run benchmarks.transfer ${ANT/--steps 40000/--steps 150000} \
  --methods airl_state_action --scale-from "$OUT/session25/transfer_ant" --workdir runs/s35/ant_average_sa
# Beside Table 1's ant state-only row, step 11 (session 38): step 10's averaged rewards
# re-optimised on f = g + γ·h(s') − h(s), which E13 chose on the rear validation ant; it goes
# beside step 10's row and replaces nothing.
RUN_OUT="$OUT/session38/ant_shaped" run benchmarks.transfer ${ANT/--steps 40000/--steps 150000} \
  --methods airl_state_only --reopt-shaped --scale-from "$OUT/session25/transfer_ant" \
  --workdir runs/s38/ant_shaped
# Table 1's maze state-only row since session 33: the package defaults with the reward averaged
# over every round (average_reward=True), scored once on the test maze on session 8's scale.
RUN_OUT="$OUT/session33/maze_average" run benchmarks.transfer --task pointmaze --seeds 5 \
  --methods airl_state_only --policy-reward g --entropy-weight 0.1 --obs-scaling bounds \
  --disc-grad-penalty 0.001 --scale-from "$OUT/maze_defaults/transfer_pointmaze" \
  --workdir runs/s33/maze_test
# ...and its state-action row, at the same default and scale (session 33).
# It ran in the state-only row's work directory, which regrid restores only once, so here it
# has its own (restore: python -m benchmarks.regrid
# docs/results/session33/maze_average_sa/transfer_pointmaze --workdir runs/s33/maze_test_sa).
RUN_OUT="$OUT/session33/maze_average_sa" run benchmarks.transfer --task pointmaze --seeds 5 \
  --methods airl_state_action --policy-reward g --entropy-weight 0.1 --obs-scaling bounds \
  --disc-grad-penalty 0.001 --scale-from "$OUT/maze_defaults/transfer_pointmaze" \
  --workdir runs/s33/maze_test_sa
