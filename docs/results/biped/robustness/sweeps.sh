#!/bin/bash
# Issue 13's sweeps, continued from wherever the last sitting stopped (README.md here):
# restores the parked unfinished runs, then runs each experiment's seeds that have not
# landed in this folder yet. Run from anywhere in the checkout; stop it at any time and
# park (README.md, "Across machines").
#
#   PY=/path/to/venv/bin/python bash docs/results/biped/robustness/sweeps.sh [SEEDS]
#
# SEEDS: seeds per setting (default 10). PY: a Python whose mujoco is 4.1.0, the simulator
# of Fig. 4.9's flat runs, which set t90. EXPS: the experiments, in order (default
# "fig4_12 fig4_13 cross"). Seeds go CHUNK (default 2) at a time, so every setting (v_p 0.3,
# 0.7, alternating) lands seed by seed instead of one setting after the other. Each chunk's
# finished runs are light-copied here at once (fig4_13's with their final models), and
# cross then walks the models of every fig4_13 seed that has landed. Commit what lands.
set -euo pipefail
cd "$(git rev-parse --show-toplevel)"
HERE=docs/results/biped/robustness
PY=${PY:-python}
SEEDS=${1:-10}
EXPS=${EXPS:-"fig4_12 fig4_13 cross"}
CHUNK=${CHUNK:-2}
export XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"

"$PY" -c 'import mujoco, sys; v = mujoco.__version__; sys.exit(0 if v == "4.1.0" else f"mujoco {v}, not 4.1.0")'

# The first seed K such that every setting of the experiment has landed seeds 0..K-1.
first_unlanded() {
    "$PY" - "$1" <<'EOF'
import json, sys
from pathlib import Path

runs = Path(sys.argv[1]) / "runs"
settings = [d for d in runs.iterdir() if d.is_dir()] if runs.is_dir() else []
def landed(setting):
    done = {int(m.parent.name.split("_")[1]) for m in setting.glob("seed_*/meta.json")
            if json.loads(m.read_text()).get("status") == "done"}
    k = 0
    while k in done:
        k += 1
    return k
print(min((landed(s) for s in settings), default=0))
EOF
}

# Light-copy the finished runs of experiment $1 into $HERE/$1.
land() {
    local keep=()
    # cross walks the 0.3 and 0.7 models, in any later sitting
    [ "$1" = fig4_13 ] && keep=(--final-models --models-of speed=0.3 --models-of speed=0.7)
    "$PY" scripts/light_copy.py "runs/$1" "$HERE/$1" "${keep[@]}"
}

# Cross-performing for the seeds whose fig4_13 runs have landed and cross's have not.
cross_landed() {
    local K M
    K=$(first_unlanded "$HERE/cross")
    M=$(first_unlanded "$HERE/fig4_13")
    if [ "$K" -lt "$M" ]; then
        echo "$(date -u +%FT%TZ) cross: seeds $K..$((M - 1))"
        "$PY" -m trmbrl.cli sweep cross --source "$HERE/fig4_13" --seed-start "$K" \
            --seeds $((M - K)) --workers 2 --quiet --out runs/cross
        land cross
    fi
}

for exp in $EXPS; do
    if [ -d "$HERE/parked/$exp" ]; then
        "$PY" scripts/park_runs.py restore "$HERE/parked/$exp" "runs/$exp"
    fi
    if [ "$exp" = cross ]; then
        cross_landed
        continue
    fi
    K=$(first_unlanded "$HERE/$exp")
    for ((start = K; start < SEEDS; start += CHUNK)); do
        n=$((SEEDS - start < CHUNK ? SEEDS - start : CHUNK))
        echo "$(date -u +%FT%TZ) $exp: seeds $start..$((start + n - 1))"
        "$PY" -m trmbrl.cli sweep "$exp" --seed-start "$start" --seeds "$n" \
            --workers 2 --quiet --out "runs/$exp"
        land "$exp"
        if [ "$exp" = fig4_13 ]; then
            cross_landed
        fi
    done
done
echo "$(date -u +%FT%TZ) $EXPS: done up to $SEEDS seeds"
