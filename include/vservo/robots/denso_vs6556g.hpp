// vservo/robots/denso_vs6556g.hpp - the DENSO VS-6556G 6-axis arm used by Keshmiri & Xie.
//
// Frames and units as in serial_arm.hpp: base frame b at the mounting face (z_b up), standard DH,
// flange frame e; metres, radians, seconds. The table is built from the public data sheet and
// drawing (the paper gives none; docs/planning.md):
//
//   i | theta offset | d (m) | a (m) | alpha
//   1 |      0       | 0.335 | 0.075 | -pi/2
//   2 |    -pi/2     | 0     | 0.270 |  0
//   3 |      0       | 0     | 0.090 | -pi/2
//   4 |      0       | 0.295 | 0     | +pi/2
//   5 |      0       | 0     | 0     | -pi/2
//   6 |      0       | 0.080 | 0     |  0
//
// FK at q = 0 puts the flange at (0.450, 0, 0.695) m with the tool z axis along +x_b. The home
// pose q = 0 is a wrist singularity (theta_5 = 0: joints 4 and 6 turn about the same axis): the
// Jacobian has rank 5 there and SerialArm::ikAll returns pairs of coincident branches (marked
// IkSolution::coincident); start tasks away from it (the shipped tests keep |q_5| > 15 deg).
// Joint limits (deg): J1 +-170, J2 -100..+135, J3 -119..+166, J4 +-190, J5 +-120, J6 +-360.
// Maximum joint speeds (deg/s): 262.5, 240, 300, 300, 300, 480.
#pragma once

#include "vservo/robots/serial_arm.hpp"

namespace vservo {

/// The VS-6556G description (name "denso_vs6556g").
SerialArmParameters densoVs6556gParameters();

/// The validated model (closed-form IK supported: spherical wrist).
SerialArm densoVs6556g();

}  // namespace vservo
