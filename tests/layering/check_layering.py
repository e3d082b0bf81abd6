#!/usr/bin/python3
"""The layers of src/ (issue 26 item 5), checked on the include lines.

    /usr/bin/python3 tests/layering/check_layering.py SRC_DIR

Fails (exit 1, naming file, line and rule) when
  - a folder includes a folder it may not (ALLOWED below: data flows
    core -> contact, geometry, neighbor -> parallel -> engine -> io ->
    scenes -> app; analysis needs only core);
  - a header includes VTK, PETSc or HDF5 (they stay inside the few .cpp
    files that use them, so the build stays quick);
  - two modules (foo.hpp + foo.cpp) of one folder include each other, other
    than the cycles listed in KNOWN_CYCLES (debt named by issue 26).
Exit 2 for a bad argument.
"""
import os
import re
import sys

ALLOWED = {
    "core": set(),
    "contact": {"core"},
    "geometry": {"core"},
    "neighbor": {"core"},
    # HistoryStore lives in neighbor; issue 26 wants it where parallel may
    # use it without reaching into the neighbour list's folder.
    "parallel": {"core", "neighbor"},
    "engine": {"core", "contact", "geometry", "neighbor", "parallel"},
    "analysis": {"core"},
    # io/hdf5_output.hpp and io/vtk_output.hpp include engine/simulation.hpp:
    # issue 26 wants io split into input (below engine) and output.
    "io": {"core", "contact", "geometry", "neighbor", "parallel", "engine"},
    "scenes": {"core", "contact", "geometry", "neighbor", "parallel", "engine", "analysis", "io"},
    "app": {"core", "contact", "geometry", "neighbor", "parallel", "engine", "analysis", "io",
            "scenes", "seeddem"},  # seeddem/version.hpp is generated
}
HEAVY = re.compile(r"#\s*include\s*<(vtk[A-Za-z0-9_]*\.h|petsc[A-Za-z0-9_]*\.h|hdf5\.h|H5[A-Za-z0-9_]*\.h)>")
INCLUDE = re.compile(r'#\s*include\s*"([a-z_]+)/([A-Za-z0-9_]+)\.hpp"')
KNOWN_CYCLES = {frozenset({"scenes/seed_transit", "scenes/metering_scene"})}


def main():
    if len(sys.argv) != 2 or not os.path.isdir(sys.argv[1]):
        print("usage: check_layering.py SRC_DIR", file=sys.stderr)
        return 2
    src = sys.argv[1]
    problems, edges = [], {}
    for folder in sorted(os.listdir(src)):
        fdir = os.path.join(src, folder)
        if not os.path.isdir(fdir):
            continue
        if folder not in ALLOWED:
            problems.append(f"{fdir}: folder '{folder}' has no place in the layers (ALLOWED)")
            continue
        for name in sorted(os.listdir(fdir)):
            if not name.endswith((".hpp", ".cpp")):
                continue
            path = os.path.join(fdir, name)
            module = f"{folder}/{os.path.splitext(name)[0]}"
            with open(path, errors="replace") as f:
                for lineno, line in enumerate(f, 1):
                    if name.endswith(".hpp") and HEAVY.search(line):
                        problems.append(f"{path}:{lineno}: a header includes "
                                        f"{HEAVY.search(line).group(1)} (keep VTK, PETSc and HDF5 "
                                        "in .cpp files)")
                    m = INCLUDE.search(line)
                    if not m:
                        continue
                    to, target = m.group(1), f"{m.group(1)}/{m.group(2)}"
                    if to != folder and to not in ALLOWED[folder]:
                        problems.append(f"{path}:{lineno}: {folder}/ may not include {to}/ "
                                        f"({target}.hpp); allowed: "
                                        f"{', '.join(sorted(ALLOWED[folder])) or 'none'}")
                    if to == folder and target != module:
                        edges.setdefault(module, set()).add(target)
    known = 0
    for a, targets in sorted(edges.items()):
        for b in sorted(targets):
            if a < b and a in edges.get(b, set()):
                if frozenset({a, b}) in KNOWN_CYCLES:
                    known += 1
                    continue
                problems.append(f"{src}: {a} and {b} include each other (a cycle inside "
                                f"{a.split('/')[0]}/)")
    for p in problems:
        print(p)
    folders = len([d for d in os.listdir(src) if os.path.isdir(os.path.join(src, d))])
    print(f"layering: {folders} folders, {sum(len(t) for t in edges.values())} same-folder module "
          f"edges, {known} known cycle(s) (issue 26), {len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
