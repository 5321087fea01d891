# expect: features[1].id: tag 3 is listed twice
# expect-line: 15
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
  - {name: a, type: tag, id: 3}
  - {name: b, type: tag, id: 3}
