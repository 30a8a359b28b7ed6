// dsmc adaptor (engine integration pending).
#include "engines.hpp"

namespace granular::compare::detail {

MethodResult run_dsmc(const Scene&, const Task&) {
  throw UsageError("the dsmc engine is not part of this build yet");
}

}  // namespace granular::compare::detail
