#!/usr/bin/env bash
# Reproduce the stopgo / SUMO comparison of the IDM platoon (README.md beside this file).
#
#   tools/compare-sumo/run.sh [--quick] [--vehicles N] [--duration S] [--repeat K]
#                             [--work DIR] [--stopgo BIN] [--build] [--no-stopgo]
#                             [--sumo-update ballistic|semi-implicit] [--no-timing] [--no-compare]
#
# First run: creates a virtual environment in the work directory and installs Eclipse SUMO
# from PyPI into it (eclipse-sumo==1.28.0). Later runs reuse it and need no network.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
sumo_version="1.28.0"

vehicles=1000
duration=300
repeat=3
work="$repo/target/compare-sumo"
stopgo="$repo/target/release/stopgo"
build=0
use_stopgo=1
extra=()

usage() {
    sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'
    cat <<'EOF'
Options:
  --quick          small case: 100 followers, 60 s (default: 1000 followers, 300 s)
  --vehicles N     IDM followers behind the leader
  --duration S     simulated seconds (a whole number of 0.1 s steps)
  --repeat K       timing rounds, each runs every program once (default 3)
  --work DIR       work directory: venv, generated files, outputs (default target/compare-sumo)
  --stopgo BIN     stopgo binary (default target/release/stopgo; built if absent)
  --build          run `cargo build --release` first even if the binary exists
  --no-stopgo      SUMO side only
  --sumo-update U  SUMO's position update: ballistic (default, the closer one to stopgo's
                   explicit Euler) or semi-implicit (SUMO's own default)
  --no-timing      skip the timed runs
  --no-compare     skip the trajectory comparison
EOF
}

while [ $# -gt 0 ]; do
    case "$1" in
        --quick) vehicles=100; duration=60 ;;
        --vehicles) vehicles="${2:?--vehicles needs a number}"; shift ;;
        --duration) duration="${2:?--duration needs seconds}"; shift ;;
        --repeat) repeat="${2:?--repeat needs a number}"; shift ;;
        --work) work="${2:?--work needs a directory}"; shift ;;
        --stopgo) stopgo="${2:?--stopgo needs a path}"; shift ;;
        --build) build=1 ;;
        --no-stopgo) use_stopgo=0 ;;
        --sumo-update)
            extra+=(--sumo-update "${2:?--sumo-update needs ballistic or semi-implicit}"); shift ;;
        --no-timing) extra+=(--no-timing) ;;
        --no-compare) extra+=(--no-compare) ;;
        -h|--help) usage; exit 0 ;;
        *) echo "run.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done

mkdir -p "$work"
work="$(cd "$work" && pwd)"
venv="$work/.venv"
py="$venv/bin/python"

# --- SUMO, in a virtual environment of its own -------------------------------------------
# (sumo.__version__ reads the metadata of a package named "sumo", which does not exist: ask
# for the distribution by its name.)
installed() {
    "$py" -c "import importlib.metadata as m, sys
sys.exit(m.version('eclipse-sumo') != '$sumo_version')" 2>/dev/null
}
if ! installed; then
    command -v python3 >/dev/null || { echo "run.sh: python3 is needed" >&2; exit 1; }
    if [ ! -x "$py" ]; then
        if ! python3 -m venv "$venv"; then
            rm -rf "$venv"
            echo "run.sh: 'python3 -m venv' failed. On Debian/Ubuntu install the venv module:" >&2
            echo "        apt-get install python3-venv   (or python3.X-venv for your python3)" >&2
            exit 1
        fi
    fi
    echo "installing eclipse-sumo==$sumo_version into $venv ..."
    t0=$(date +%s.%N)
    "$py" -m pip install --quiet "eclipse-sumo==$sumo_version"
    t1=$(date +%s.%N)
    install_s=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')
    echo "$install_s" > "$work/install-seconds.txt"
    echo "installed in $install_s s"
fi
sumo_home="$("$py" -c 'import sumo; print(sumo.SUMO_HOME)')"
export SUMO_HOME="$sumo_home"
if ! "$sumo_home/bin/sumo" --version >/dev/null 2>&1; then
    echo "run.sh: $sumo_home/bin/sumo does not start. Missing system libraries:" >&2
    ldd "$sumo_home/bin/sumo" | grep 'not found' >&2 || true
    echo "        (Debian/Ubuntu: apt-get install libgl1 libglu1-mesa libx11-6 libxext6 libxrender1)" >&2
    exit 1
fi
echo "$("$sumo_home/bin/sumo" --version | head -1)"

# --- stopgo -------------------------------------------------------------------------------
stopgo_args=()
if [ "$use_stopgo" = 1 ]; then
    if [ "$build" = 1 ] || [ ! -x "$stopgo" ]; then
        if [ "$stopgo" = "$repo/target/release/stopgo" ] && command -v cargo >/dev/null; then
            echo "building stopgo (cargo build --release) ..."
            (cd "$repo" && cargo build --release --quiet) || echo "run.sh: cargo build failed"
        fi
    fi
    if [ -x "$stopgo" ]; then
        stopgo_args=(--stopgo "$stopgo")
    else
        echo "stopgo: no binary at $stopgo; SUMO side only"
    fi
fi

install_args=()
if [ -f "$work/install-seconds.txt" ]; then
    install_args=(--install-s "$(cat "$work/install-seconds.txt")")
fi

exec "$py" "$here/bench.py" --work "$work" --sumo-home "$sumo_home" \
    --vehicles "$vehicles" --duration-s "$duration" --repeat "$repeat" \
    ${stopgo_args[@]+"${stopgo_args[@]}"} ${install_args[@]+"${install_args[@]}"} \
    ${extra[@]+"${extra[@]}"}
