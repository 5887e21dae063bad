#include "Core/Render/TransferFunctionPresets.h"

#include "Core/Common/Error.h"

#include <cmath>

namespace darksheet
{

const std::vector<PresetNode>& TransferFunctionPreset(const std::string& name)
{
  static const std::vector<PresetNode> cosmicWeb{
    { -0.5, 0.05, 0.00, 0.15, 0.0 },
    { 0.3, 0.45, 0.10, 0.65, 0.03 },
    { 1.2, 0.95, 0.35, 0.40, 0.15 },
    { 2.2, 1.00, 0.75, 0.20, 0.5 },
    { 3.5, 1.00, 1.00, 0.95, 0.9 },
  };
  static const std::vector<PresetNode> column{
    { -0.5, 0.0, 0.0, 0.0, 0.0 },
    { 2.0, 1.0, 1.0, 1.0, 0.02 },
  };
  if (name == "cosmic-web")
  {
    return cosmicWeb;
  }
  if (name == "column")
  {
    return column;
  }
  throw Error("unknown transfer-function preset '" + name + "' (known: cosmic-web, column)");
}

TransferFunction SampleTransferFunctionPreset(
  const std::string& name, double meanDensity, double spacing, int tableSize)
{
  const std::vector<PresetNode>& nodes = TransferFunctionPreset(name);
  if (!(meanDensity > 0.0) || !(spacing > 0.0) || tableSize < 2)
  {
    throw Error("transfer-function preset needs a positive mean density and spacing");
  }
  const double mean = std::log10(meanDensity);
  TransferFunction tf;
  tf.Scale = ScalarScale::Log10;
  tf.RangeMin = mean + nodes.front().LogOverdensity;
  tf.RangeMax = mean + nodes.back().LogOverdensity;
  tf.ScalarOpacityUnitDistance = spacing;
  tf.Colors.resize(tableSize);
  tf.Opacities.resize(tableSize);
  std::size_t segment = 0;
  for (int i = 0; i < tableSize; ++i)
  {
    const double s = nodes.front().LogOverdensity +
      (nodes.back().LogOverdensity - nodes.front().LogOverdensity) * i / (tableSize - 1);
    while (segment + 2 < nodes.size() && s > nodes[segment + 1].LogOverdensity)
    {
      ++segment;
    }
    const PresetNode& a = nodes[segment];
    const PresetNode& b = nodes[segment + 1];
    const double w =
      std::min(1.0, std::max(0.0, (s - a.LogOverdensity) / (b.LogOverdensity - a.LogOverdensity)));
    tf.Colors[i] = glm::vec3(a.R + w * (b.R - a.R), a.G + w * (b.G - a.G), a.B + w * (b.B - a.B));
    tf.Opacities[i] = static_cast<float>(a.Opacity + w * (b.Opacity - a.Opacity));
  }
  return tf;
}

} // namespace darksheet
