"""Real images: a dot tracked along an image sequence (docs/python.md, "Real images").

ViSP's mire-2 sequence (visp-images-data: 384 x 288 grey PGM files numbered from 1, a target of
four dots moving), the dot at pixel (85, 179) in the first image, tracked for 60 frames. The
first frame is found by counting the delivered frames (`enumerate`), not by `f.index == 0`:
with the source's `first` = 0 and files numbered from 1, file 0 is a failed frame (skipped by
frames()) and the first delivered frame has index 1.
Run: PYTHONPATH=build/python python3 examples/python/track_dot_sequence.py [PATTERN]
"""
import sys

import vservo

visp = "/usr/share/visp-images-data/ViSP-images/mire-2/image.%04d.pgm"
pattern = sys.argv[1] if len(sys.argv) > 1 else visp
settings = vservo.ImageSourceSettings()
settings.max_frames = 60

cam = vservo.CameraIntrinsics(600, 600, 192, 144, 384, 288)   # the images' size (a calibration's intrinsics)
dot = vservo.DotTracker(vservo.DotTrackerSettings(), cam)
for k, f in enumerate(vservo.frames(vservo.ImageFileSource(pattern, settings))):  # uint8 (H, W) images
    ok = dot.initialise(f.image, [85, 179]) if k == 0 else dot.track(f.image)      # k counts delivered frames
    print(f.index, f.capture_time_s, dot.status, dot.centroid, dot.normalized)     # px; undistorted

if dot.status != vservo.FeatureStatus.Ok or dot.lost_frames != 0:
    sys.exit(f"the dot was lost ({dot.lost_frames} frames)")
