#!/usr/bin/env python3
"""Checks the layer rules of ARCHITECTURE.md on every #include "..." in the tree.

fixedpoint/ includes nothing of ours; pipeline/ only fixedpoint/ and itself; hal/ only
fixedpoint/, pipeline/types/ and itself; firmware/ anything but tools/. Prints one line per
violation and exits 1 if there is any.
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')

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
