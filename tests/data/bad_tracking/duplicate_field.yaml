# expect: camera.fx_px: duplicate field (it appears more than once)
# expect-line: 8
source:
  path: /usr/share/visp-images-data/ViSP-images/line/image.%04d.pgm
  first: 1
camera:
  fx_px: 600
  fx_px: 601
  fy_px: 600
  u0_px: 182
  v0_px: 128
  width_px: 365
  height_px: 256
features:
  - name: edge
    type: line
    points_px: [[140, 30], [290, 220]]
