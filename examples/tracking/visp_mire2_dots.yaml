# The four small dots of the moving target of ViSP's test data (visp-images-data: mire-2/, 501
# frames, 384 x 288), each tracked from a pixel of the first frame (docs/real-images.md). Nominal
# intrinsics (the data set gives none).
source:
  path: /usr/share/visp-images-data/ViSP-images/mire-2/image.%04d.pgm
  first: 1
  fps: 25
camera:
  fx_px: 600
  fy_px: 600
  u0_px: 192
  v0_px: 144
  width_px: 384
  height_px: 288
features:
  - {name: dot1, type: dot, at_px: [85, 179]}
  - {name: dot2, type: dot, at_px: [215, 166]}
  - {name: dot3, type: dot, at_px: [242, 247]}
  - {name: dot4, type: dot, at_px: [93, 265]}
output:
  overlay: png
  overlay_every: 50
