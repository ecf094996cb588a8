#include "esvo/common/types.hpp"

namespace esvo {

void EventChunk::append(const EventChunk& other, std::size_t begin, std::size_t end) {
  const auto b = static_cast<std::ptrdiff_t>(begin);
  const auto e = static_cast<std::ptrdiff_t>(end);
  t_us.insert(t_us.end(), other.t_us.begin() + b, other.t_us.begin() + e);
  x.insert(x.end(), other.x.begin() + b, other.x.begin() + e);
  y.insert(y.end(), other.y.begin() + b, other.y.begin() + e);
  polarity.insert(polarity.end(), other.polarity.begin() + b, other.polarity.begin() + e);
}

}  // namespace esvo
