#pragma once
/// Whether this is the AddressSanitizer + UndefinedBehaviorSanitizer tree (make test-sanitize),
/// where code runs several times slower. Tests that repeat one end-to-end run at many points
/// take a few of them there; the release tree runs them all.
namespace tofarm::common {
#ifdef TOFARM_SANITIZED_BUILD
inline constexpr bool kSanitizedBuild = true;
#else
inline constexpr bool kSanitizedBuild = false;
#endif
}  // namespace tofarm::common
