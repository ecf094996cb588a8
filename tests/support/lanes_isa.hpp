#pragma once
// Kernel tests run once per instruction-set level: a TEST_P of a fixture derived from IsaTest runs with
// active_isa() capped at its level, and reports a skip (GTEST_SKIP, naming the level) where this
// machine cannot run it (the CPU lacks it, or ESVO_ISA caps below it). Nothing runs in its place.

#include <gtest/gtest.h>

#include <ostream>
#include <string>

#include "esvo/common/isa.hpp"

namespace esvo {
// gtest's name for a level in messages.
inline void PrintTo(Isa isa, std::ostream* os) { *os << isa_name(isa); }
}  // namespace esvo

namespace esvo::test {

// Whether kernels of `isa` run here: the CPU has it and ESVO_ISA does not cap below it.
inline bool isa_runnable(Isa isa) {
  const Isa previous = cap_isa(Isa::Avx512);
  const bool runs = isa <= active_isa();
  cap_isa(previous);
  return runs;
}

class IsaTest : public ::testing::TestWithParam<Isa> {
 protected:
  void SetUp() override {
    if (!isa_supported(GetParam())) {
      GTEST_SKIP() << isa_name(GetParam()) << ": this CPU runs at most " << isa_name(detected_isa());
    }
    if (!isa_runnable(GetParam())) GTEST_SKIP() << isa_name(GetParam()) << ": ESVO_ISA caps the level below it";
    previous_ = cap_isa(GetParam());
  }
  void TearDown() override { cap_isa(previous_); }

 private:
  Isa previous_ = Isa::Avx512;
};

inline std::string isa_param_name(const ::testing::TestParamInfo<Isa>& info) {
  return std::string(isa_name(info.param));
}

}  // namespace esvo::test

// Instantiates the TEST_Ps of `Suite` (derived from test::IsaTest) for every level, best first.
#define ESVO_INSTANTIATE_ISA_TESTS(Suite) \
  INSTANTIATE_TEST_SUITE_P(Isa, Suite, ::testing::ValuesIn(::esvo::kAllIsas), ::esvo::test::isa_param_name)
