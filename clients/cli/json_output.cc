#include "clients/cli/json_output.h"

#include <iostream>

namespace motiondb {
namespace cli {

std::string JsonText(const Json& value) {
  return value.dump(-1, ' ', /*ensure_ascii=*/false,
                    Json::error_handler_t::replace);
}

void PrintJson(const Json& value) { std::cout << JsonText(value) << "\n"; }

}  // namespace cli
}  // namespace motiondb
