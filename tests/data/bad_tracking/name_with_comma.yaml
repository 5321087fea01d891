# expect: features[0].name: a name without commas, quotes or line breaks, not empty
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
  - {name: 'a,b', type: dot, at_px: [10, 10]}
