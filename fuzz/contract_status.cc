#include "fuzz/contract_status.h"

#include <cstdio>
#include <cstdlib>
#include <utility>

namespace drc::fuzz {

Status ContractBroken(std::string why, std::string field) {
  return Status(StatusCode::kInternal, std::string(kContractBroken) + why, std::move(field));
}

void AbortIfBroken(const Status& status) {
  if (status.ok()) return;
  std::fprintf(stderr, "%s\n", status.ToString().c_str());
  std::abort();
}

}  // namespace drc::fuzz
