#!/bin/sh
# The core-only consumer's binary, and the vservo libraries it loads, need no OpenCV, JSON,
# YAML, IPOPT or MuJoCo shared library.
set -e
deps=$(ldd "$1/consumer_core")
echo "$deps" | grep -q 'libvservo_core' || { echo "consumer_core does not link libvservo_core"; exit 1; }
if echo "$deps" | grep -E 'opencv|ipopt|yaml|mujoco'; then
  echo "a core-only consumer loads the libraries above"
  exit 1
fi
"$1/consumer_core"
