// Image sizes as the command line spells them ("1600x900").
#pragma once

#include <string>

namespace occloop {

/// Parses "WIDTHxHEIGHT" (pixels, each 1 to 8192), e.g. "1600x900".
/// @throws std::invalid_argument naming the text otherwise.
void ParseResolution(const std::string& text, int* width, int* height);

}  // namespace occloop
