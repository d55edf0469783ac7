#pragma once
// printf into a std::string.
#include <string>

namespace magvis {

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace magvis
