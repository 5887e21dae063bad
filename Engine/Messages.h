// DarkSheet GL engine: how its messages write sizes.
#pragma once

#include <cstddef>
#include <sstream>
#include <string>

namespace darksheet
{

/// "12.5 MiB".
inline std::string MiB(std::size_t bytes)
{
  std::ostringstream s;
  s.precision(3);
  s << static_cast<double>(bytes) / (1024.0 * 1024.0) << " MiB";
  return s.str();
}

} // namespace darksheet
