#!/usr/bin/env python3
"""Checks that every C++ source of ours is formatted as .clang-format says (clang-format 14,
Debian 12's). Prints the files that are not, and how to fix them; exits 1 if there is any."""
import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
SKIPPED = 77  # CTest's SKIP_RETURN_CODE for this test
FOLDERS = ("base", "bus", "fixedpoint", "pipeline", "hal", "firmware", "tools", "tests")


def main():
    clang_format = shutil.which("clang-format")
    if not clang_format:
        print("skipped: clang-format is missing (toolchain/install-deps.sh installs it)")
        return SKIPPED
    version = subprocess.run([clang_format, "--version"], capture_output=True, text=True).stdout
    if "version 14." not in version:
        print(f"skipped: .clang-format is kept with clang-format 14 (Debian 12's), this is {version.strip()}")
        return SKIPPED
    sources = sorted(p for folder in FOLDERS for p in (ROOT / folder).rglob("*")
                     if p.suffix in (".cpp", ".hpp", ".h") and "corpus" not in p.parts)
    unformatted = []
    for path in sources:
        result = subprocess.run([clang_format, "--dry-run", "--Werror", str(path)], capture_output=True, text=True)
        if result.returncode != 0:
            unformatted.append(path.relative_to(ROOT))
    for path in unformatted:
        print(f"{path}: not clang-formatted (clang-format -i {path})")
    print(f"format: {len(sources)} files, {len(unformatted)} not formatted")
    return 1 if unformatted or not sources else 0


if __name__ == "__main__":
    sys.exit(main())
