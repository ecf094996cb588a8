// Included by a kernel source after `#define ESVO_LANES_KERNEL "<kernels>.inc"`, inside an anonymous
// namespace: compiles those kernels twice, into namespaces v4 (x86-64-v4, AVX-512) and v3 (x86-64-v3,
// AVX2), which the caller dispatches on active_isa() (esvo/common/isa.hpp); Isa::Scalar runs the
// kernel's plain C++ twin.
// The same C++ under -ffp-contract=off in each: the results are bit-identical, only the instruction
// selection differs. GCC does not define __AVX512*__ under the target pragma, so the kernels see
// ESVO_LANES_X86_64_V4 instead (1 in v4, else 0).
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v4")
#define ESVO_LANES_X86_64_V4 1
namespace v4 {
#include ESVO_LANES_KERNEL
}  // namespace v4
#pragma GCC pop_options
#undef ESVO_LANES_X86_64_V4
#define ESVO_LANES_X86_64_V4 0
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v3")
namespace v3 {
#include ESVO_LANES_KERNEL
}  // namespace v3
#pragma GCC pop_options
#undef ESVO_LANES_X86_64_V4
#undef ESVO_LANES_KERNEL
