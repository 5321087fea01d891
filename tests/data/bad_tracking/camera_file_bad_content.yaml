# expect: camera.width_px: must be between 1 and 100000, got 0
# expect-line: 6
# expect-file: bad_camera.camera
source:
  path: /usr/share/visp-images-data/ViSP-images/line/image.%04d.pgm
  first: 1
camera_file: bad_camera.camera
features:
  - name: edge
    type: line
    points_px: [[140, 30], [290, 220]]
