#pragma once
/// Numbers in text: printed whole whatever their size, and read back whole.

#include <optional>
#include <string>

namespace tofarm::common {

/// `v` with `decimals` decimals, as "%.*f" prints it; a number too wide for that (|v| above
/// about 1e40) in its shortest exact form with an exponent ("1e+300") instead, so that a huge
/// value is never cut or dropped. NaN and infinities print as "nan", "inf" and "-inf".
std::string FormatFixed(double v, int decimals);

/// FormatFixed(v, decimals) padded on the left with spaces to at least `width` characters.
std::string FormatFixed(double v, int decimals, int width);

/// The number that is all of `text`, in std::stod's syntax ("0.25", "1e-3", "nan"); nullopt
/// when `text` is empty, is not a number or has anything after it ("0.25 mm").
std::optional<double> ParseWholeNumber(const std::string& text);

}  // namespace tofarm::common
