// md adaptor (engine integration pending).
#include "engines.hpp"

namespace granular::compare::detail {

MethodResult run_md(const Scene&, const Task&) {
  throw UsageError("the md engine is not part of this build yet");
}

}  // namespace granular::compare::detail
