#pragma once
// Adaptors from a scene to each engine's own parameters (engines never see a
// scene). One function per engine family; run_task dispatches on the method.
#include "granular/compare/runner.hpp"

namespace granular::compare::detail {

MethodResult run_theory(const Scene& s, const Task& t);
MethodResult run_dsmc(const Scene& s, const Task& t);
MethodResult run_md(const Scene& s, const Task& t);

}  // namespace granular::compare::detail
