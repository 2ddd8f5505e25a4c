// Every allocation of the align tests' program is counted (allocation_count.cpp replaces
// operator new), so that a test can check that the live path's steady state allocates nothing.
#pragma once

namespace lipmotion::testing {

// Allocations made by operator new so far in this program.
long allocations_so_far();

}  // namespace lipmotion::testing
