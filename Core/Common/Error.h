// DarkSheet core: the error type every core function throws.
//
// The core never prints; it throws darksheet::Error with a message that names the file
// (or input) and the problem. The thin VTK adapters catch it, report it through
// vtkErrorMacro and produce an empty output, so bad input never crashes ParaView.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace darksheet
{

class Error : public std::runtime_error
{
public:
  explicit Error(const std::string& message)
    : std::runtime_error(message)
  {
  }
};

/// Thrown when a caller-supplied cancellation callback asked a computation to stop; the
/// computation's outputs are then incomplete and must be discarded.
class Cancelled : public Error
{
public:
  explicit Cancelled(const std::string& message)
    : Error(message)
  {
  }
};

/// A number as error messages quote it (the stream's default form, e.g. "nan", "1e+300").
inline std::string DescribeNumber(double value)
{
  std::ostringstream stream;
  stream << value;
  return stream.str();
}

} // namespace darksheet
