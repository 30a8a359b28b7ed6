#pragma once
// compare's name for core's strided, non-owning view of N velocities
// (core/include/granular/core/velocity_view.hpp), which the statistics read.
#include "granular/core/velocity_view.hpp"

namespace granular::compare {

using VelocityView = core::VelocityView;

}  // namespace granular::compare
