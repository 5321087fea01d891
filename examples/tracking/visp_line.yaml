# The real edge of ViSP's test data (Debian visp-images-data: line/, 33 frames, 365 x 256),
# tracked from two points of the first frame (docs/real-images.md). The camera is not given with
# the data: nominal intrinsics, no distortion (the lines are in pixels either way).
source:
  path: /usr/share/visp-images-data/ViSP-images/line/image.%04d.pgm
  first: 1
  fps: 25
camera:
  fx_px: 600
  fy_px: 600
  u0_px: 182
  v0_px: 128
  width_px: 365
  height_px: 256
features:
  - name: edge
    type: line
    points_px: [[140, 30], [290, 220]]
output:
  overlay: png
  overlay_every: 8
