#!/bin/bash
# The metering postprocess tools on the paper's own data (issue 7): the
# bench tables reproduce Tables 5 and 6 of paper 001, and Table 3 written as
# sweep CSVs (what scaling/metering_sweeps.py writes), reassembled by
# postprocess/metering_table3_sim.py and fitted by `seeddem doe fit`, gives
# the paper's Table 4 Q_O model (SS 538.09, F 30.60), the same as the fit of
# tests/data/paper001_table3.csv itself (doe_cli.sh). So the coded/actual
# mapping, the run order and the centre replicates of the assembler are right.
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
cd "$WORK"
PY=/usr/bin/python3

if $PY "$SRC/postprocess/metering_bench_tables.py" --paper-check >out.txt 2>&1; then
  e2e_pass "bench tables: Tables 5 and 6 from the paper's data"
else
  e2e_fail "bench tables --paper-check" "$(tail -5 out.txt)"
fi

# Table 3 as sweep CSVs: the corners and axial runs in one file, the six
# centre runs as six replicates (seeds 1-6), in shuffled order.
$PY - "$SRC/tests/data/paper001_table3.csv" <<'PY'
import csv, random, sys
rows = [r for r in csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#"))]
random.seed(3)
random.shuffle(rows)
hdr = "sweep,NP_kPa,AV_rad_s,CA_deg,row,seed,spacings,QI,MI,multiple,CV,wall_s,seeds,seed_mass_g\n"
out = {"a.csv": [hdr], "b.csv": [hdr]}
centre = 0
for r in rows:
    c = [int(r[k]) for k in ("NP_coded", "AV_coded", "CA_coded")]
    pt = (1.5 + c[0], 2.5 + c[1], 60 + 15 * c[2])
    seed = -1
    f = "a.csv"
    if c == [0, 0, 0]:
        centre += 1
        seed, f = centre, "b.csv"
    for row, q, m in (("OC", r["QI_O"], r["MI_O"]), ("IC", r["QI_I"], r["MI_I"])):
        out[f].append(f"X,{pt[0]:g},{pt[1]:g},{pt[2]:g},{row},{seed},90,{q},{m},0,0,0,91,0.2\n")
for f, lines in out.items():
    open(f, "w").writelines(lines)
PY
if $PY "$SRC/postprocess/metering_table3_sim.py" a.csv b.csv --table3 "$SRC/tests/data/paper001_table3.csv" \
  --out t3.csv >out.txt 2>&1 && grep -q "20 of 20" out.txt; then
  e2e_pass "table3_sim: 20 of 20 runs"
else
  e2e_fail "table3_sim" "$(tail -3 out.txt)"
fi
if "$SEEDDEM" doe fit t3.csv --response QI_O --response MI_O --format json --out-dir fits >out.txt 2>&1 &&
  $PY - <<'PY'; then
import json
f = json.load(open("fits/fit_QI_O.json"))
assert abs(f["model"]["ss"] - 538.09) < 0.005 and abs(f["model"]["F"] - 30.60) < 0.005, f["model"]
PY
  e2e_pass "doe fit of the reassembled Table 3: Table 4 Q_O model SS 538.09, F 30.60"
else
  e2e_fail "doe fit of the reassembled Table 3" "$(tail -5 out.txt)"
fi

# A missing point is reported, not invented.
grep -v "^X,0.5,1.5,45" a.csv >a2.csv
$PY "$SRC/postprocess/metering_table3_sim.py" a2.csv b.csv --table3 "$SRC/tests/data/paper001_table3.csv" \
  --out t3b.csv >out.txt 2>&1
grep -q "19 of 20" out.txt && grep -q "not simulated: Table 3 runs 1$" out.txt &&
  e2e_pass "a missing run is named" || e2e_fail "a missing run is named" "$(cat out.txt)"

# The bench tables of three replicates: Table 5's SE is the n-divisor std.
{
  echo "sweep,NP_kPa,AV_rad_s,CA_deg,row,seed,spacings,QI,MI,multiple,CV,wall_s,seeds,seed_mass_g"
  for s in 1 2 3; do
    q=$(echo "94.58 94.17 95.42" | cut -d' ' -f$s)
    echo "BENCH,1.63,1.5,60,OC,$s,240,$q,2.5,0,15,0,241,0.58"
    echo "BENCH,1.63,1.5,60,IC,$s,240,94.17,1.67,0,15,0,241,0.60"
  done
} >bench.csv
$PY "$SRC/postprocess/metering_bench_tables.py" bench.csv >out.txt 2>&1
grep -q "QI OC:  94.58  94.17  95.42 |  94.72 |  0.52" out.txt &&
  e2e_pass "bench tables of replicates: mean 94.72, SE 0.52" ||
  e2e_fail "bench tables of replicates" "$(cat out.txt)"
e2e_finish
