#!/usr/bin/env python3
"""Checks the layer rules of ARCHITECTURE.md on every #include "..." and <...> in the tree.

base/ and fixedpoint/ include nothing of ours; base/ no third-party library either (the
standard library and POSIX only). pipeline/ includes base/, fixedpoint/ and itself; hal/
base/, fixedpoint/, pipeline/types/ and itself; bus/ base/ and itself (and LCM's generated
types); firmware/ anything but tools/; tools/ base/, bus/ and hal/, and scanmon only base/ and
bus/. The plain types that hal/ and pipeline/ share (pipeline/include/pipeline/types/) include
nothing but fixedpoint/, Eigen, the standard library and each other.

Each device backend (hal/<name>/: openni2, freenect, v4l2, usb, gpiod) is a library of its
own: no other part of hal/ includes it, and in firmware/ only its wiring file
(firmware/src/backends/<name>.cpp) does. Prints one line per violation and exits 1 if there is
any.
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
INCLUDE = re.compile(r'^\s*#\s*include\s+(["<])([^">]+)[">]')
TYPES_DIR = ROOT / "pipeline" / "include" / "pipeline" / "types"
BACKENDS = ("openni2", "freenect", "v4l2", "usb", "gpiod")

# layer -> include prefixes it may use (its own headers are always allowed)
ALLOWED = {
    "base": [],
    "fixedpoint": [],
    "pipeline": ["base/", "fixedpoint/"],
    "hal": ["base/", "fixedpoint/", "pipeline/types/"],
    "bus": ["base/"],
    "firmware": ["base/", "fixedpoint/", "pipeline/", "hal/", "bus/"],
    "tools": ["base/", "bus/", "hal/"],
}
NARROWER = {"tools/scanmon": ["base/", "bus/"]}  # the laptop monitor links no sensor library
OURS = ("base/", "fixedpoint/", "pipeline/", "hal/", "bus/", "firmware/", "tools/")


def allowed_in_types(target):
    standard = "/" not in target and not target.endswith(".h")  # <vector>, <cstdint>, ...
    return standard or target.startswith(("Eigen/", "fixedpoint/", "pipeline/types/"))


POSIX = {"unistd.h", "fcntl.h", "errno.h", "signal.h", "pthread.h", "dirent.h", "poll.h", "time.h"}


def is_standard_or_posix(target):
    """<vector>, <cstdio>: the C++ library; <unistd.h>, <sys/stat.h>: POSIX. Anything else is not."""
    return ("/" not in target and "." not in target) or target in POSIX or target.startswith("sys/")


def backend_of(path):
    """The backend a hal/ file belongs to, or None."""
    rel = path.relative_to(ROOT).parts
    if len(rel) > 3 and rel[0] == "hal" and rel[1] == "src" and rel[2] in BACKENDS:
        return rel[2]
    if len(rel) > 4 and rel[:3] == ("hal", "include", "hal") and rel[3] in BACKENDS:
        return rel[3]
    return None


def check(path, layer, target, bracket):
    """The violation text for one include, or None."""
    rel = path.relative_to(ROOT)
    if path.is_relative_to(TYPES_DIR) and not allowed_in_types(target):
        return f"pipeline/types/ may not include {target}"
    if layer == "base" and bracket == "<" and not is_standard_or_posix(target):
        return f"base/ includes no third-party library: {target}"
    if target.startswith("hal/") and target.split("/")[1] in BACKENDS:
        backend = target.split("/")[1]
        if layer == "hal" and backend_of(path) not in (None, backend):
            return f"backend hal/{backend_of(path)}/ may not include another backend's {target}"
        if layer == "hal" and backend_of(path) is None:
            return f"hal/'s core may not include the {backend} backend's {target}"
        if layer == "firmware" and rel.as_posix() != f"firmware/src/backends/{backend}.cpp":
            return f"only firmware/src/backends/{backend}.cpp may include {target}"
    if not target.startswith(OURS) or target.startswith(layer + "/"):
        return None  # a local, private, own-layer or third-party header
    scope, allowed = layer, ALLOWED[layer]
    for prefix, narrower in NARROWER.items():
        if rel.as_posix().startswith(prefix + "/"):
            scope, allowed = prefix, narrower
    if not any(target.startswith(p) for p in allowed):
        return f"{scope}/ may not include {target}"
    return None


def main():
    violations = []
    for layer in ALLOWED:
        for path in sorted((ROOT / layer).rglob("*")):
            if path.suffix not in (".hpp", ".h", ".cpp"):
                continue
            for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
                match = INCLUDE.match(line)
                if match:
                    problem = check(path, layer, match.group(2), match.group(1))
                    if problem:
                        violations.append(f"{path.relative_to(ROOT)}:{number}: {problem}")
    for v in violations:
        print(v)
    print(f"layer rules: {len(violations)} violation(s)")
    return 1 if violations else 0


if __name__ == "__main__":
    sys.exit(main())
