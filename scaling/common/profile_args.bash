# Shared by scaling/profile_step.sh and scaling/profile_callgrind.sh: their
# options and the benchmark executable they profile.
#   profile_args NAME EXTRA_OPTION EXTRA_VAR "$@"
# parses --build, --n, --E, --out and the script's own EXTRA_OPTION (e.g.
# --cycles into CYCLES) over the defaults the caller set, and sets EXE to
# BUILD's seeddem_peer_bench (exit 1 if it is missing, 2 on an unknown option).
profile_args() {
  local name=$1 extra_opt=$2 extra_var=$3
  shift 3
  while [ $# -gt 0 ]; do
    case "$1" in
      --build) BUILD=$2; shift 2 ;;
      --n) N=$2; shift 2 ;;
      --E) E=$2; shift 2 ;;
      --out) OUT=$2; shift 2 ;;
      "$extra_opt") printf -v "$extra_var" '%s' "$2"; shift 2 ;;
      *) echo "$name: unknown option $1" >&2; exit 2 ;;
    esac
  done
  EXE=$(realpath "$BUILD")/scaling/seeddem_peer_bench
  [ -x "$EXE" ] || { echo "$name: $EXE not found" >&2; exit 1; }
}
