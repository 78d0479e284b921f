#!/usr/bin/env python3
"""Checks the layer rules of ARCHITECTURE.md on every #include "..." and <...> in the tree.

fixedpoint/ includes nothing of ours; pipeline/ only fixedpoint/ and itself; hal/ only
fixedpoint/, pipeline/types/ and itself; firmware/ anything but tools/. The plain types that
hal/ and pipeline/ share (pipeline/include/pipeline/types/) include nothing but fixedpoint/,
Eigen, the standard library and each other. Prints one line per violation and exits 1 if
there is any.
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
INCLUDE = re.compile(r'^\s*#\s*include\s+["<]([^">]+)[">]')
TYPES_DIR = ROOT / "pipeline" / "include" / "pipeline" / "types"


def allowed_in_types(target):
    standard = "/" not in target and not target.endswith(".h")  # <vector>, <cstdint>, ...
    return standard or target.startswith(("Eigen/", "fixedpoint/", "pipeline/types/"))

# layer -> include prefixes it may use (its own headers are always allowed)
ALLOWED = {
    "fixedpoint": [],
    "pipeline": ["fixedpoint/"],
    "hal": ["fixedpoint/", "pipeline/types/"],
    "firmware": ["fixedpoint/", "pipeline/", "hal/"],
}
OURS = ("fixedpoint/", "pipeline/", "hal/", "firmware/", "tools/")


def main():
    violations = []
    for layer, allowed in ALLOWED.items():
        for path in sorted((ROOT / layer).rglob("*")):
            if path.suffix not in (".hpp", ".h", ".cpp"):
                continue
            for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
                match = INCLUDE.match(line)
                if not match:
                    continue
                target = match.group(1)
                if path.is_relative_to(TYPES_DIR) and not allowed_in_types(target):
                    violations.append(f"{path.relative_to(ROOT)}:{number}: pipeline/types/ may not include {target}")
                    continue
                if not target.startswith(OURS) or target.startswith(layer + "/"):
                    continue  # a local, private or own-layer header
                if not any(target.startswith(prefix) for prefix in allowed):
                    violations.append(f"{path.relative_to(ROOT)}:{number}: {layer}/ may not include {target}")
    for v in violations:
        print(v)
    print(f"layer rules: {len(violations)} violation(s)")
    return 1 if violations else 0


if __name__ == "__main__":
    sys.exit(main())
