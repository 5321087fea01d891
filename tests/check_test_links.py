#!/usr/bin/env python3
"""Each test program links only what it tests (CTest test_links).

Lists the shared libraries every test program of the build loads (ldd) and fails when
  - a test of vservo::core (geometry, features, robots, control, the loop, the fast numerics)
    loads any OpenCV library, an image codec, or a vservo library other than libvservo_core;
  - any other test program, the vservo libraries or the command line load an image codec or a
    video back end (OpenCV's imgcodecs and videoio, libjxl, libhwy, GDAL, FFmpeg's codecs), except
    the image-file tests, which read image files themselves, and test_visp (optional, only with
    ViSP), whose oracle runs ViSP's simulated camera: vpSimulatorCamera is in libvisp_robot, which
    links libvisp_io and OpenCV's codecs;
  - a program listed in tests/memcheck_tests.txt is an image-file test or loads an image codec
    (valgrind cannot run the codecs' load-time code on every CPU: docs/robustness.md).
Usage: check_test_links.py SOURCE_DIR BUILD_DIR
"""
import json
import os
import re
import subprocess
import sys

CORE_TESTS = ["test_core", "test_geometry", "test_features", "test_robots", "test_control", "test_loop", "test_fast_numerics", "test_hexapod"]
IMAGE_FILE_TESTS = {"test_image_sources", "test_real_trackers", "test_calibration", "test_bad_tracking"}
# ViSP's vpSimulatorCamera (libvisp_robot) links libvisp_io and its codecs (tests/test_visp_tasks.cpp).
VISP_ROBOT_TESTS = {"test_visp"}
CODEC = re.compile(r"lib(opencv_imgcodecs|opencv_videoio|jxl|hwy|gdal|avcodec|avformat|gst)[^ ]*\.so")
OPENCV = re.compile(r"libopencv_[a-z0-9_]+\.so")
VSERVO_NON_CORE = re.compile(r"libvservo(_planning|_vision)?\.so")


def libraries(path):
    out = subprocess.run(["ldd", path], capture_output=True, text=True, check=False).stdout
    return [line.split()[0] for line in out.splitlines() if "=>" in line or line.strip().startswith("/")]


def is_elf_program(path):
    if not os.path.isfile(path) or not os.access(path, os.X_OK):
        return False
    with open(path, "rb") as f:
        return f.read(4) == b"\x7fELF"


def main():
    source, build = sys.argv[1], sys.argv[2]
    tests_dir = os.path.join(build, "tests")
    # The programs this build's CTest runs (not leftovers of another configuration), and those
    # built for memcheck only.
    listing = subprocess.run(["ctest", "--test-dir", build, "--show-only=json-v1"], capture_output=True, text=True, check=True)
    registered = set()
    for t in json.loads(listing.stdout).get("tests", []):
        cmd = t.get("command") or []
        if cmd and os.path.dirname(os.path.abspath(cmd[0])) == os.path.abspath(tests_dir):
            registered.add(os.path.basename(cmd[0]))
    memcheck_built = set()
    failures = []
    memcheck = []
    with open(os.path.join(source, "tests", "memcheck_tests.txt")) as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith("#"):
                memcheck.append(line.split()[0])
    for name in memcheck:
        if is_elf_program(os.path.join(tests_dir, name)):
            memcheck_built.add(name)
    programs = sorted(p for p in registered | memcheck_built if p.startswith("test_") and is_elf_program(os.path.join(tests_dir, p)))
    for name in CORE_TESTS:
        if name not in programs:
            failures.append(f"{name}: the core test program is missing from {tests_dir} (renamed? update {__file__})")
    checked = [(os.path.join(tests_dir, p), p) for p in programs]
    extras = ["app/vservo", "src/libvservo_core.so", "src/libvservo_planning.so", "src/libvservo_vision.so", "src/libvservo.so"]
    python_dir = os.path.join(build, "python", "vservo")
    if os.path.isdir(python_dir):
        extras += [os.path.join("python", "vservo", f) for f in sorted(os.listdir(python_dir)) if f.startswith("_vservo") and f.endswith(".so")]
    for extra in extras:
        path = os.path.join(build, extra)
        if os.path.exists(path):
            checked.append((path, extra))
        else:
            failures.append(f"{extra}: missing from the build")
    for path, name in checked:
        libs = libraries(path)
        codecs = sorted({l for l in libs if CODEC.search(l)})
        print(f"{name}: {len(libs)} shared libraries" + (f", image codecs: {' '.join(codecs)}" if codecs else ""))
        if name in CORE_TESTS:
            bad = sorted({l for l in libs if OPENCV.search(l) or CODEC.search(l) or VSERVO_NON_CORE.search(l)})
            if bad:
                failures.append(f"{name}: a test of vservo::core loads {' '.join(bad)}")
        elif codecs and name not in IMAGE_FILE_TESTS and name not in VISP_ROBOT_TESTS:
            failures.append(f"{name}: loads the image codecs ({' '.join(codecs)}) though it reads no image file "
                            "(they belong in the plugin libvservo_image_codecs.so, loaded on first use)")
        if name in memcheck and (codecs or name in IMAGE_FILE_TESTS):
            failures.append(f"{name}: listed in tests/memcheck_tests.txt but loads or reads image files")
    for name in memcheck:
        if name not in programs:
            failures.append(f"{name}: listed in tests/memcheck_tests.txt but not built")
    if failures:
        print("\n".join(["", "test_links: FAILED"] + failures))
        return 1
    print(f"test_links: {len(checked)} programs and libraries checked; core tests load no OpenCV, none but the image-file tests load a codec")
    return 0


if __name__ == "__main__":
    sys.exit(main())
