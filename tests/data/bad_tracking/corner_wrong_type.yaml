# expect: features[0].at_px: expected a list, got '12'
# expect-line: 14
source:
  path: /usr/share/visp-images-data/ViSP-images/line/image.%04d.pgm
  first: 1
camera:
  fx_px: 600
  fy_px: 600
  u0_px: 182
  v0_px: 128
  width_px: 365
  height_px: 256
features:
  - {name: c, type: corner, at_px: 12}
