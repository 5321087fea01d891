// Private: what every IPOPT user of the planning layer shares (the trajectory planner,
// planner.cpp, and the predictive controller, predictive.cpp).
#pragma once

#include <mutex>

#include <IpReturnCodes.hpp>

namespace vservo::detail {

/// A bound of this size is no bound to IPOPT (it treats |bound| >= 1e19 as none).
inline constexpr double kIpoptInf = 1e20;

/// Debian's IPOPT 3.11 solves with the sequential MUMPS, whose Fortran state is global: two
/// solves at once in one process corrupt each other (IPOPT guards this itself only from 3.14,
/// coin-or/Ipopt#733). Every IPOPT solve of the process goes through this lock, so planners and
/// predictive controllers may be used from several threads (e.g. vservo sweep); everything else
/// in a run stays parallel.
std::mutex& ipoptMutex();

/// IPOPT's ApplicationReturnStatus as its enumerator's name (a string literal).
const char* ipoptStatusName(Ipopt::ApplicationReturnStatus s);

}  // namespace vservo::detail
