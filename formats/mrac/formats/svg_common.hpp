// The SVG helpers of the report's figures (defined in html_report.cpp), shared by every SVG writer
// of formats/ so that all figures have one style: text escaping, number formatting, tick steps, and
// an inline figure turned into a standalone file with the page's style.
#pragma once

#include <string>

namespace mrac::formats::svg {

/// `s` with & < > " escaped for XML text and attribute values.
std::string escape(const std::string& s);
/// `x` in fixed notation with `prec` decimals.
std::string number(double x, int prec = 3);
/// A "nice" tick step (1, 2 or 5 × 10^k) giving about five ticks over `range`.
double tickStep(double range);
/// An inline <svg> of the page as a standalone document: XML declaration, the page's style inside.
std::string standalone(const std::string& inline_svg);

}  // namespace mrac::formats::svg
