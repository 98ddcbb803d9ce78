#pragma once
// SVG to PNG through librsvg and cairo, for plots on slides (the engine writes SVG only).
#include <string>

namespace granary::server {

// The image at `scale` times its own pixel size (2: sharp on a projector). Throws
// std::runtime_error when librsvg cannot read the SVG.
std::string png_from_svg(const std::string& svg, double scale = 2.0);

}  // namespace granary::server
