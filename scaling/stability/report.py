#!/usr/bin/python3
"""stability.csv -> stability.md (a markdown table next to it)."""
import csv
import os
import sys

path = sys.argv[1]
rows = list(csv.DictReader(open(path)))
cols = ["group", "case", "verdict", "stop_reason", "max_overlap_ratio", "max_speed_m_s",
        "energy_error", "steps", "lost", "wall_s", "note"]
for r in rows:
    note = []
    try:
        if float(r.get("energy_error") or 0) > 0.1 and r["verdict"] in ("stable", "warned"):
            note.append("energy error > 10 % not caught by the guards")
    except ValueError:
        pass
    r["note"] = "; ".join(note)
md = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
for r in rows:
    md.append("| " + " | ".join(str(r.get(c, "")) for c in cols) + " |")
out = os.path.splitext(path)[0] + ".md"
open(out, "w").write("\n".join(md) + "\n")
print("\n".join(md))
print("written:", path, out)
