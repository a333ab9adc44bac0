#!/usr/bin/env bash
# Rollout throughput of scenebot-worker processes over loopback DDS: the learner with 1 and with 2
# workers (one thread each, the same envs per worker), on the walking clip of the training recipe.
# Reports rollout samples/s (samples / time the learner waited for its batches) and the ratio.
#   bench/worker_scaling.sh [BUILD_DIR] [ITERATIONS] [ENVS_PER_WORKER]
set -euo pipefail
build="${1:-build}"; iterations="${2:-8}"; envs="${3:-24}"
root="$(cd "$(dirname "$0")/.." && pwd)"
case "$build" in /*) ;; *) build="$root/$build" ;; esac
data="${SCENEBOT_DATA:-$root/../shared/data}"
[ -f "$data/g1_lafan1_csv/walk1_subject1.csv" ] || { echo "shared data not found (set SCENEBOT_DATA)"; exit 0; }
work="$(mktemp -d)"; trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT
domain=$((200 + RANDOM % 30))
one=""
echo "| rollout workers (1 thread, $envs envs each) | rollout samples/s | vs 1 worker |"
echo "|---|---|---|"
for n in 1 2; do
  cat > "$work/train$n.yaml" <<YAML
seed: 1
iterations: $iterations
output: out$n
envs: $envs
steps_per_env: 24
workers: $n
worker_timeout_s: 10
transport: {domain_id: $domain}
ppo: {torch_threads: 1}
motions:
  - {motion: $data/g1_lafan1_csv/walk1_subject1.csv, fps: 30, end_s: 12}
YAML
  pids=()
  for w in $(seq 1 "$n"); do
    "$build/bin/scenebot-worker" "$work/train$n.yaml" --threads 1 --envs "$envs" --name "w$w" > "$work/w$n$w.log" 2>&1 &
    pids+=($!)
  done
  "$build/bin/scenebot" train "$work/train$n.yaml" --fresh > "$work/learner$n.log" 2>&1
  kill "${pids[@]}" 2>/dev/null || true; wait "${pids[@]}" 2>/dev/null || true
  # skip the first two iterations (discovery, first weights); columns by name (metrics.csv grows)
  rate=$(awk -F, 'NR == 1 {for (i = 1; i <= NF; ++i) col[$i] = i; next}
                  NR > 3 {s += $col["samples"]; t += $col["rollout_s"]}
                  END {if (!("samples" in col) || !("rollout_s" in col) || t <= 0) exit 1; printf "%.0f", s / t}' \
         "$work/out$n/metrics.csv") || { echo "worker_scaling: no samples/rollout_s in $work/out$n/metrics.csv" >&2; exit 1; }
  [ -z "$one" ] && one=$rate
  echo "| $n | $rate | $(awk -v a="$rate" -v b="$one" 'BEGIN {printf "%.2fx", a/b}') |"
  domain=$((domain + 1))
done
# for bench/run_all (bench/report.hpp's format)
if [ -n "${SCENEBOT_BENCH_JSON:-}" ]; then
  ratio=$(awk -v a="$rate" -v b="$one" 'BEGIN {printf "%.4f", a/b}')
  met=$(awk -v r="$ratio" 'BEGIN {print (r >= 1.5) ? "true" : "false"}')
  echo "{\"bench\": \"workers\", \"metric\": \"rollout samples/s, 2 DDS workers vs 1\", \"ratio\": $ratio, \"baseline\": \"1 worker\", \"goal\": \">= 1.5\", \"met\": $met}" >> "$SCENEBOT_BENCH_JSON"
fi
