#pragma once
// The instruction sets the vector kernels (src/<module>/kernels/) are built for, and the one switch that
// picks among them. Every kernel equals a plain C++ twin bit for bit (its unit test checks it on every
// level the CPU runs), so no result depends on the level chosen: it only changes the speed.

#include <optional>
#include <string_view>

namespace esvo {

// Ordered: a level includes the ones below it.
//   Scalar: the plain C++ twins (any CPU).
//   Avx2:   x86-64-v3 (AVX2, FMA, BMI1/2, ...; the kernels never contract to FMA: -ffp-contract=off).
//   Avx512: x86-64-v4 (x86-64-v3 plus AVX-512 F, BW, CD, DQ, VL).
enum class Isa { Scalar = 0, Avx2 = 1, Avx512 = 2 };

// The best level this CPU runs (__builtin_cpu_supports("x86-64-v3" / "x86-64-v4")), detected once.
[[nodiscard]] Isa detected_isa() noexcept;

// The level the kernels run: the detected one, capped by the environment variable ESVO_ISA
// (scalar | avx2 | avx512, read once; an unknown value is ignored, with a warning) and by cap_isa().
[[nodiscard]] Isa active_isa() noexcept;

// Whether the CPU runs `isa` (a kernel of that level may be called directly, as the kernel tests do).
[[nodiscard]] bool isa_supported(Isa isa) noexcept;

// Caps active_isa() at `cap` (for tests and benchmarks; not thread-safe against running kernels) and
// returns the previous cap. Isa::Avx512 lifts the cap.
Isa cap_isa(Isa cap) noexcept;

[[nodiscard]] std::string_view isa_name(Isa isa) noexcept;
[[nodiscard]] std::optional<Isa> parse_isa(std::string_view name) noexcept;

// The levels from the best down to Scalar.
inline constexpr Isa kAllIsas[] = {Isa::Avx512, Isa::Avx2, Isa::Scalar};

}  // namespace esvo

// The target attributes of the kernels of each level, exactly the sets detected_isa() tests:
// [[ESVO_TARGET_AVX512]] void f_avx512(...);
#define ESVO_TARGET_AVX2 gnu::target("arch=x86-64-v3")
#define ESVO_TARGET_AVX512 gnu::target("arch=x86-64-v4")
