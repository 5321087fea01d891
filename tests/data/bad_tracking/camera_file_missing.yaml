# expect: tests/data/bad_tracking/no_such_camera.yaml': no such camera file
# expect-line: 6
source:
  path: /usr/share/visp-images-data/ViSP-images/line/image.%04d.pgm
  first: 1
camera_file: no_such_camera.yaml
features:
  - name: edge
    type: line
    points_px: [[140, 30], [290, 220]]
