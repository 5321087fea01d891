# expect: give the camera as a camera: block or as camera_file:, exactly one
# expect-line: 3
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
camera_file: cam.yaml
features:
  - name: edge
    type: line
    points_px: [[140, 30], [290, 220]]
