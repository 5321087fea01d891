# expect: camera.distortion: k1, k2, k3: the radial distortion folds back within 0.2 of the axis (normalised)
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
  distortion:
    k1: -60
features:
  - name: edge
    type: line
    points_px: [[140, 30], [290, 220]]
