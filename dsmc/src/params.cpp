#include "granular/dsmc/params.hpp"

#include <charconv>
#include <cmath>
#include <numbers>

namespace granular::dsmc {

namespace {

std::string shortest(double x) {
  if (std::isnan(x)) return "nan";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

void require(bool ok, const char* name, double x, const char* range) {
  if (!ok) throw ParameterError(name, x, range);
}

}  // namespace

ParameterError::ParameterError(const std::string& parameter, double value, const std::string& range)
    : ParameterError(parameter, shortest(value), range) {}

ParameterError::ParameterError(const std::string& parameter, const std::string& value,
                               const std::string& range)
    : std::invalid_argument(parameter + " = " + value + " is outside " + range) {}

Kernel parse_kernel(const std::string& name) {
  if (name == "hs") return Kernel::HardSpheres;
  if (name == "mm") return Kernel::PseudoMaxwell;
  throw ParameterError("kernel", "'" + name + "'", "{hs, mm}");
}

const char* kernel_name(Kernel k) noexcept { return k == Kernel::HardSpheres ? "hs" : "mm"; }

ForcingScheme parse_forcing_scheme(const std::string& name) {
  if (name == "exact") return ForcingScheme::Exact;
  if (name == "sync") return ForcingScheme::Synchronous;
  if (name == "pairs") return ForcingScheme::RandomPairs;
  throw ParameterError("forcing_scheme", "'" + name + "'", "{exact, sync, pairs}");
}

const char* forcing_scheme_name(ForcingScheme s) noexcept {
  switch (s) {
    case ForcingScheme::Exact:
      return "exact";
    case ForcingScheme::Synchronous:
      return "sync";
    case ForcingScheme::RandomPairs:
      return "pairs";
  }
  return "?";
}

void validate(const Params& p) {
  // Pair indices are stored in 32 bits.
  require(p.particles >= 2 && p.particles <= (std::size_t{1} << 31), "N", double(p.particles), "[2, 2^31]");
  const double e = p.restitution, nu = p.volume_fraction, F = p.forcing;
  require(e >= 0.0 && e <= 1.0, "e", e, "[0, 1]");
  // nu = 0 would mean no collisions at all (the collision time is infinite).
  require(nu > 0.0 && nu < 0.74, "nu", nu, "(0, 0.74)");
  require(F >= 0.0 && std::isfinite(F), "F", F, "[0, inf)");
  if (F > 0.0 && e == 1.0)
    throw ParameterError("e", e,
                         "[0, 1) when the forcing F > 0: elastic spheres under white noise have no steady "
                         "state (T grows as 2Ft)");
  require(p.initial_temperature >= 0.0 && std::isfinite(p.initial_temperature), "T0", p.initial_temperature,
          "[0, inf) (0: reference temperature)");
  require(p.transient >= 0.0 && std::isfinite(p.transient), "transient", p.transient, "[0, inf)");
  require(p.interval > 0.0 && std::isfinite(p.interval), "interval", p.interval, "(0, inf)");
  require(p.snapshots >= 1, "snapshots", double(p.snapshots), "[1, inf)");
  require(p.majorant >= 2.0 && p.majorant <= 20.0, "majorant", p.majorant, "[2, 20]");
  const std::string scheme = std::string("'") + forcing_scheme_name(p.forcing_scheme) + "'";
  if (p.forcing_scheme != ForcingScheme::Exact && !(F > 0.0))
    throw ParameterError("forcing_scheme", scheme, "{exact} when F = 0 (kicks need forcing)");
  require(p.kick_ratio > 0.0 && std::isfinite(p.kick_ratio), "kick_ratio", p.kick_ratio, "(0, inf)");
  require(p.kicked_particles == 0 || (p.kicked_particles >= 2 && p.kicked_particles <= p.particles),
          "kicked_particles", double(p.kicked_particles), "[2, N] (0: all particles)");
  if (p.kicked_particles != 0 && p.forcing_scheme != ForcingScheme::Synchronous)
    throw ParameterError("kicked_particles", shortest(double(p.kicked_particles)),
                         "{0} with forcing_scheme " + scheme + " (a subset applies to the sync scheme)");
}

double chi_carnahan_starling(double nu) noexcept {
  return (1.0 - 0.5 * nu) / ((1.0 - nu) * (1.0 - nu) * (1.0 - nu));
}

double reference_temperature(const Params& p) {
  validate(p);
  if (p.forcing > 0.0) {
    const double n = 6.0 * p.volume_fraction / std::numbers::pi;
    const double chi = chi_carnahan_starling(p.volume_fraction);
    const double e = p.restitution;
    // Hard spheres: loss per particle 2 sqrt(pi)(1-e^2) n chi T^{3/2}. Pseudo-Maxwell:
    // collisions do not prefer fast pairs, <|g|^2> = 6T instead of <|g|^3>/<|g|> = 8T,
    // so the loss is 3/4 of that and T^{3/2} is 4/3 times larger (dsmc/README.md).
    const double kernel_factor = p.kernel == Kernel::HardSpheres ? 1.0 : 4.0 / 3.0;
    const double T32 =
        kernel_factor * 3.0 * p.forcing / (2.0 * std::sqrt(std::numbers::pi) * (1.0 - e * e) * n * chi);
    return std::cbrt(T32 * T32);
  }
  return p.initial_temperature > 0.0 ? p.initial_temperature : 1.0;
}

double reference_collision_time(const Params& p) {
  const double T = reference_temperature(p);
  const double n = 6.0 * p.volume_fraction / std::numbers::pi;
  return 1.0 /
         (4.0 * std::sqrt(std::numbers::pi) * n * chi_carnahan_starling(p.volume_fraction) * std::sqrt(T));
}

}  // namespace granular::dsmc
