#include "kinesphere/motion.h"

#include <algorithm>
#include <cctype>
#include <string>

#include "util/text_util.h"

namespace kinesphere {

double MetresPer(Unit unit) {
  switch (unit) {
    case Unit::kMillimetre:
      return 0.001;
    case Unit::kCentimetre:
      return 0.01;
    case Unit::kMetre:
      return 1.0;
    case Unit::kInch:
      return 0.0254;
    case Unit::kCmu:
      return 0.0254 / 0.45;
  }
  return 1.0;
}

std::string_view UnitName(Unit unit) {
  switch (unit) {
    case Unit::kMillimetre:
      return "mm";
    case Unit::kCentimetre:
      return "cm";
    case Unit::kMetre:
      return "m";
    case Unit::kInch:
      return "in";
    case Unit::kCmu:
      return "cmu";
  }
  return "?";
}

std::optional<Unit> ParseUnit(std::string_view name) {
  std::string n = internal::ToLower(name);
  if (n == "mm" || n == "millimetre" || n == "millimetres" ||
      n == "millimeter" || n == "millimeters")
    return Unit::kMillimetre;
  if (n == "cm" || n == "centimetre" || n == "centimetres" ||
      n == "centimeter" || n == "centimeters")
    return Unit::kCentimetre;
  if (n == "m" || n == "metre" || n == "metres" || n == "meter" ||
      n == "meters")
    return Unit::kMetre;
  if (n == "in" || n == "inch" || n == "inches") return Unit::kInch;
  if (n == "cmu") return Unit::kCmu;
  return std::nullopt;
}

std::string_view UpAxisName(UpAxis up) {
  return up == UpAxis::kY ? "y" : up == UpAxis::kZ ? "z" : "x";
}

std::optional<UpAxis> ParseUpAxis(std::string_view name) {
  std::string n = internal::ToLower(name);
  if (n == "y" || n == "+y") return UpAxis::kY;
  if (n == "z" || n == "+z") return UpAxis::kZ;
  if (n == "x" || n == "+x") return UpAxis::kX;
  return std::nullopt;
}

std::string_view ProvenanceName(Provenance p) {
  switch (p) {
    case Provenance::kFile:
      return "file";
    case Provenance::kInferred:
      return "inferred";
    case Provenance::kDefault:
      return "default";
    case Provenance::kUser:
      return "user";
  }
  return "?";
}

}  // namespace kinesphere
