# expect: missing required field 'source'
# expect-line: 3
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
