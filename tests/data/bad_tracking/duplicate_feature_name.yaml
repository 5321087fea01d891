# expect: features[1].name: 'edge' names two features
# expect-line: 17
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
  - name: edge
    type: line
    points_px: [[140, 30], [290, 220]]
  - name: edge
    type: dot
    at_px: [10, 10]
