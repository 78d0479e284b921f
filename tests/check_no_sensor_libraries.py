#!/usr/bin/env python3
"""usage: check_no_sensor_libraries.py BINARY

Fails when `ldd BINARY` lists a sensor or board library (OpenNI2, libfreenect, libusb,
libgpiod, libv4l2): the laptop tools link the bus library, never the backends
(ARCHITECTURE.md). Prints what it found.
"""
import re
import subprocess
import sys

SENSOR_LIBRARIES = re.compile(r"lib(OpenNI2|freenect|usb-1\.0|gpiod|v4l2|v4lconvert)\b")


def main():
    binary = sys.argv[1]
    listing = subprocess.run(["ldd", binary], check=True, capture_output=True, text=True).stdout
    linked = [line.split()[0] for line in listing.splitlines() if line.strip()]
    found = [name for name in linked if SENSOR_LIBRARIES.search(name)]
    print(f"{binary}: {len(linked)} shared libraries")
    for name in found:
        print(f"  links a sensor library: {name}")
    return 1 if found or not linked else 0


if __name__ == "__main__":
    sys.exit(main())
