#!/usr/bin/env bash
# Replays every kept crasher (tests/fuzz/regressions/<harness>_*) through the
# normal seeddem build: scene_* with `seeddem check` (must exit 0 or 2: a
# refusal, never a crash or another code), stl_* as a mesh wall's file
# (exit 2 with a message at the wall's file key, or 0).
#   bash replay_regressions.sh <path-to-seeddem> <source-dir>
set -u
seeddem=$1
src=$2
dir=$src/tests/fuzz/regressions
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_ess_singleton_isolated=1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export OMPI_MCA_orte_tmpdir_base=$tmp/.ompi
mkdir -p "$OMPI_MCA_orte_tmpdir_base"
# 2 GB of address space: an input that made a reader allocate gigabytes
# (the stl_oom_* ones) fails here instead of passing slowly.
ulimit -v 2000000
n=0
fail=0
for f in "$dir"/scene_* "$dir"/stl_*; do
  [ -f "$f" ] || continue
  n=$((n + 1))
  case $(basename "$f") in
    scene_*) timeout 60 "$seeddem" check "$f" >"$tmp/out" 2>&1 ;;
    stl_*)
      cp "$f" "$tmp/mesh.stl"
      source "$src/tests/e2e/lib.bash"
      write_tiny_scene "$tmp/s.yaml"
      cat >>"$tmp/s.yaml" <<EOF2
  - {name: m, type: mesh, material: aluminium, file: mesh.stl}
EOF2
      # the walls list is not last in the tiny scene: put the mesh into it
      /usr/bin/python3 - "$tmp/s.yaml" <<'EOF2'
import sys
p = sys.argv[1]; lines = open(p).read().splitlines(True)
mesh = lines.pop()  # the appended wall line
i = next(k for k, l in enumerate(lines) if l.startswith("insertion:"))
lines.insert(i, mesh)
open(p, "w").write("".join(lines))
EOF2
      timeout 60 "$seeddem" check "$tmp/s.yaml" >"$tmp/out" 2>&1 ;;
  esac
  code=$?
  if [ "$code" -eq 0 ] || [ "$code" -eq 2 ]; then
    echo "ok    $(basename "$f"): exit $code"
  else
    echo "FAIL  $(basename "$f"): exit $code"; sed 's/^/      /' "$tmp/out" | tail -5; fail=1
  fi
done
echo "$n regression inputs replayed"
exit $fail
