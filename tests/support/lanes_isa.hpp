#pragma once
// The estimation lane kernels at every instruction set, for the tests that compare them with their
// scalar references.

#include "esvo/estimation/small_solve.hpp"

namespace esvo::test {

// Runs `body` with the vector kernels capped at each instruction set (x86-64-v4, x86-64-v3, the
// baseline; a level the CPU lacks runs the best one it has), then restores the level.
template <class F>
void for_each_lanes_isa(F body) {
  for (const int cap : {4, 3, 0}) {
    const int previous = estimation::cap_lanes_isa_level(cap);
    body();
    estimation::cap_lanes_isa_level(previous);
  }
}

}  // namespace esvo::test
