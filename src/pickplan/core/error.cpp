#include "pickplan/core/error.hpp"

namespace pickplan {

std::string_view to_string(Status s) {
  switch (s) {
    case Status::kOk:
      return "ok";
    case Status::kTimeout:
      return "timeout";
    case Status::kNoResult:
      return "no_result";
  }
  return "unknown";
}

}  // namespace pickplan
