#include "core/image_size.h"

#include <cstdio>
#include <stdexcept>

namespace occloop {

void ParseResolution(const std::string& text, int* width, int* height) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w <= 0 || h <= 0 || w > 8192 ||
      h > 8192) {
    throw std::invalid_argument("resolution must be WIDTHxHEIGHT with positive sizes up to 8192, got '" + text + "'");
  }
  *width = w;
  *height = h;
}

}  // namespace occloop
