#!/usr/bin/env bash
# End-to-end: stability guards and soft start (issue 10).
#  - a speed above guards.speed_max stops every rank at one step: exit 4,
#    message with step, time, particle gid, position and the quantity, a
#    final checkpoint at that step;
#  - a time step far above the Rayleigh limit (force: true) is stopped by a
#    guard (exit 4), not by a crash;
#  - a dense insertion with 20 % overlaps: with soft_start it ends settled
#    with no particle fast or lost; without, the largest speed is much higher;
#  - bad guards / soft_start keys: exit 2 with file:line: key.
#   bash stability_guards.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
PY=/usr/bin/python3
MPI=(mpirun -np 2 --bind-to core)
TINY=$WORK/tiny.yaml
write_tiny_scene "$TINY"
cat >>"$TINY" <<'EOF2'
output: {snapshot_interval: 0.005, vtk: {enabled: false}, checkpoint: {interval: 0}}
EOF2

# --- speed limit -----------------------------------------------------------------
timeout 120 "${MPI[@]}" "$SEEDDEM" run "$TINY" --out "$WORK/speed" --set guards.speed_max=0.05 \
  --set guards.interval=5 >"$WORK/speed.out" 2>&1
code=$?
msg=$(grep -o 'unstable run stopped at .*' "$WORK/speed.out" | head -1)
step=$(echo "$msg" | grep -o 'at step [0-9]*' | grep -o '[0-9]*')
ck=$(ls "$WORK/speed/checkpoints" 2>/dev/null | grep '\.h5$' | tail -1)
if [ "$code" -eq 4 ] && echo "$msg" | grep -q "largest speed .* m/s (particle [0-9]* at x = (.*) above guards.speed_max 0.05 m/s" &&
  [ "$ck" = "$(printf 'checkpoint_%010d.h5' "$step")" ] && [ $((step % 5)) -eq 0 ]; then
  e2e_pass "speed guard: exit 4 at step $step with $ck: ${msg:0:150}"
else
  e2e_fail "speed guard: exit $code, checkpoint '$ck'" "$(tail -6 "$WORK/speed.out")"
fi
[ -e "$WORK/speed/summary.json" ] && e2e_fail "speed guard: summary.json written" ||
  e2e_pass "speed guard: no summary.json"

# --- a far too large time step --------------------------------------------------
timeout 120 "${MPI[@]}" "$SEEDDEM" run "$TINY" --quiet --out "$WORK/dt" \
  --set simulation.timestep.rayleigh_factor=8 --set simulation.timestep.force=true \
  --set simulation.duration=0.05 --set 'insertion.0.velocity=[0, 0, -1]' >"$WORK/dt.out" 2>&1
code=$?
if [ "$code" -eq 4 ] && grep -q "unstable run stopped at" "$WORK/dt.out"; then
  e2e_pass "dt = 8 T_R: stopped by a guard (exit 4): $(grep -o 'largest [a-z]* [0-9.e+-]* [%m/s]*\|non-finite\|[0-9]* of [0-9]* particles left' "$WORK/dt.out" | head -1)"
else
  e2e_fail "dt = 8 T_R: exit $code, want 4" "$(tail -5 "$WORK/dt.out")"
fi

# --- soft start of a dense insertion (20 % overlaps) -----------------------------
DENSE=$WORK/dense.yaml
sed -e '/^insertion:/,$d' "$TINY" >"$DENSE"
sed -i -e 's/duration: 0.01/duration: 0.15/' -e 's/^output:.*$//' "$DENSE"
cat >>"$DENSE" <<'EOF2'
insertion:
  - material: seed
    count: 400
    radius: 0.0018
    method: lattice
    spacing: 0.00324
    max_overlap: 0.2
    region:
      min: [-0.0195, -0.0195, 0.0001]
      max: [0.0195, 0.0195, 0.04]
output: {snapshot_interval: 0.05, vtk: {enabled: false}, checkpoint: {interval: 0}}
EOF2
# spacing 0.00324 m = 1.8 R: lattice neighbours overlap by 0.2 R (20 % of
# the radius, the quantity the guards measure).
timeout 300 "${MPI[@]}" "$SEEDDEM" run "$DENSE" --out "$WORK/soft" \
  --set 'soft_start={speed_limit: 0.1, overlap_end: 0.01}' >"$WORK/soft.out" 2>&1
c1=$?
timeout 300 "${MPI[@]}" "$SEEDDEM" run "$DENSE" --quiet --out "$WORK/hard" \
  --set guards.speed_max=1000 --set guards.overlap_stop=10 --set guards.overlap_warn=10 >"$WORK/hard.out" 2>&1
c2=$?
if [ "$c1" -eq 0 ] && [ "$c2" -eq 0 ]; then
  read -r ov0 vs ves kes lost vh keh < <($PY - "$WORK/soft/summary.json" "$WORK/hard/summary.json" <<'EOF2'
import json, sys
s, h = (json.load(open(p)) for p in sys.argv[1:3])
print(s["soft_start"]["initial_max_overlap_ratio"], s["guards"]["max_speed_m_s"],
      s["guards"]["speed_warn_m_s"], s["metrics"]["final_kinetic_energy_J"],
      s["metrics"]["lost_particles"], h["guards"]["max_speed_m_s"],
      h["metrics"]["final_kinetic_energy_J"])
EOF2
  )
  echo "      dense 20 %: initial overlap $ov0; soft start: max speed $vs m/s, final KE $kes J, lost $lost; without: max speed $vh m/s, final KE $keh J"
  if $PY -c "import sys; sys.exit(0 if 0.19 < $ov0 < 0.21 and $vs < 0.5 * $ves and $kes < 1e-5 and $kes < 0.01 * $keh and $lost == 0 and $vh > 10 * $vs else 1)"; then
    e2e_pass "soft start: 20 % overlaps end settled (max speed $vs m/s, KE $kes J, none lost); without it $vh m/s"
  else
    e2e_fail "soft start: overlap $ov0, speeds $vs vs $vh m/s (warn $ves), final KE $kes J, lost $lost"
  fi
  grep -q "soft start ended at step" "$WORK/soft.out" && e2e_pass "soft start: ended and said so" ||
    e2e_fail "soft start: no end message" "$(grep -i soft "$WORK/soft.out")"
else
  e2e_fail "dense runs exit 0 (soft $c1, hard $c2)" "$(tail -5 "$WORK/soft.out")" "$(tail -5 "$WORK/hard.out")"
fi

# --- bad keys: exit 2 with file:line: key ------------------------------------------
bad() {  # LABEL WANT YAML-SNIPPET
  local f=$WORK/bad.yaml
  cp "$TINY" "$f"
  printf '%s\n' "$3" >>"$f"
  "$SEEDDEM" check "$f" >"$WORK/bad.out" 2>&1
  local code=$?
  if [ "$code" -eq 2 ] && grep -qE -- "$2" "$WORK/bad.out"; then e2e_pass "bad input: $1"
  else e2e_fail "bad input: $1 (exit $code)" "$(cat "$WORK/bad.out")"; fi
}
bad "guards.overlap_stop < 0" "bad.yaml:[0-9]+: key 'guards.overlap_stop'" $'guards:\n  overlap_stop: -0.1'
bad "guards.interval 0" "bad.yaml:[0-9]+: key 'guards.interval'" $'guards:\n  interval: 0'
bad "misspelt guards key" "key 'guards.speeed_max': unknown key \\(did you mean 'speed_max'\\?\\)" $'guards:\n  speeed_max: 3'
bad "warn above stop" "key 'guards.overlap_warn'" $'guards:\n  overlap_warn: 0.5\n  overlap_stop: 0.2'
bad "soft_start.speed_limit text" "key 'soft_start.speed_limit'" $'soft_start:\n  speed_limit: fast'
"$SEEDDEM" check "$TINY" --set insertion.0.max_overlap=0.7 >"$WORK/bad.out" 2>&1
code=$?
if [ "$code" -eq 2 ] && grep -q "key 'insertion.0.max_overlap'" "$WORK/bad.out"; then
  e2e_pass "bad input: insertion.max_overlap 0.7"
else e2e_fail "bad input: insertion.max_overlap 0.7 (exit $code)" "$(cat "$WORK/bad.out")"; fi
e2e_finish
