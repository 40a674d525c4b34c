#pragma once
/// Numbers in text output, whole whatever their size.

#include <string>

namespace tofarm::common {

/// `v` with `decimals` decimals, as "%.*f" prints it; a number too wide for that (|v| above
/// about 1e40) in its shortest exact form with an exponent ("1e+300") instead, so that a huge
/// value is never cut or dropped. NaN and infinities print as "nan", "inf" and "-inf".
std::string FormatFixed(double v, int decimals);

/// FormatFixed(v, decimals) padded on the left with spaces to at least `width` characters.
std::string FormatFixed(double v, int decimals, int width);

}  // namespace tofarm::common
