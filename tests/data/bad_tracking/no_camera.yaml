# expect: give the camera as a camera: block or as camera_file:, exactly one
# expect-line: 3
source:
  path: /usr/share/visp-images-data/ViSP-images/line/image.%04d.pgm
  first: 1
features:
  - name: edge
    type: line
    points_px: [[140, 30], [290, 220]]
