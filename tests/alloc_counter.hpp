// Counts heap allocations (the whole malloc family, which operator new and Eigen's aligned
// allocator both end up in) while a guard is alive. Linked into test_no_alloc only: it
// interposes malloc for the whole process, including libvservo.so.
#pragma once

#include <cstddef>

namespace vservo::testing {

/// False in builds where the hooks cannot be installed (AddressSanitizer owns malloc there).
bool allocationCountingAvailable();

/// Counts the allocations made during its lifetime.
class AllocationGuard {
 public:
  AllocationGuard();
  std::size_t count() const;

 private:
  std::size_t start_;
};

}  // namespace vservo::testing
