# ViSP's AprilTag test image (visp-images-data: AprilTag/AprilTag.pgm, 36h11 tags of 53 mm) with
# the camera of ViSP's own test (docs/real-images.md compares with its ground truth).
source:
  path: /usr/share/visp-images-data/ViSP-images/AprilTag
camera:
  fx_px: 615.1674805
  fy_px: 615.1675415
  u0_px: 312.1889954
  v0_px: 243.4373779
  width_px: 640
  height_px: 480
features:
  - {name: tag8, type: tag, id: 8, size_mm: 53}
  - {name: tag12, type: tag, id: 12, size_mm: 53}
  - {name: tag19, type: tag, id: 19, size_mm: 53}
apriltag:
  family: 36h11
