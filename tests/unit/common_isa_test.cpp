// The one ISA switch (esvo/common/isa.hpp): names, the programmatic cap, and its interplay with the
// detected level.
#include <gtest/gtest.h>

#include "esvo/common/isa.hpp"

namespace esvo {
namespace {

TEST(Isa, NamesRoundTrip) {
  for (const Isa isa : kAllIsas) EXPECT_EQ(parse_isa(isa_name(isa)), isa);
  EXPECT_FALSE(parse_isa("sse2").has_value());
  EXPECT_FALSE(parse_isa("").has_value());
}

TEST(Isa, CapLowersTheActiveLevelAndRestores) {
  const Isa uncapped = active_isa();
  EXPECT_LE(uncapped, detected_isa());
  EXPECT_TRUE(isa_supported(Isa::Scalar));
  const Isa previous = cap_isa(Isa::Scalar);
  EXPECT_EQ(active_isa(), Isa::Scalar);
  cap_isa(Isa::Avx2);
  EXPECT_EQ(active_isa(), uncapped < Isa::Avx2 ? uncapped : Isa::Avx2);
  cap_isa(previous);
  EXPECT_EQ(active_isa(), uncapped);
}

}  // namespace
}  // namespace esvo
