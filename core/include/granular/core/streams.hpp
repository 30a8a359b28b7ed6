#pragma once
// Every random stream of every engine, in one list (after HOOMD-blue's
// RNGIdentifiers.h): a new stream is added here, with an id no other stream
// of its variant has, before any code draws from it. tests/core checks that
// the ids are unique and that the streams' first words differ.
//
// What an id means depends on the generator variant (rng.hpp):
//   Xoshiro256ss (MD): the `stream` argument of the seeding,
//     Xoshiro256ss(seed, id).
//   Xoshiro256pp (DSMC): the number of long jumps (2^192 steps each) from the
//     replica's scalar generator Xoshiro256pp(seed, replica), which is itself
//     `replica` jumps of 2^128 from splitmix64(seed). The replica id is
//     dsmc::Params::stream. Since replica * 2^128 < 2^192, no two sequences
//     of any replica overlap within 2^128 draws.
#include <array>
#include <cstdint>
#include <string_view>

namespace granular::core::stream {

enum class Variant { Xoshiro256ss, Xoshiro256pp };

struct Stream {
  std::string_view name;
  Variant variant;
  std::uint64_t id;
  std::string_view draws;  ///< what the engine draws from it, in order
};

// MD (md/src/simulation.cpp)
inline constexpr std::uint64_t md_initial = 0;  ///< lattice-site choice, then initial velocities
inline constexpr std::uint64_t md_forcing = 1;  ///< kick times, kicked pairs or subsets, kick vectors

// DSMC (dsmc/src/gas.cpp): long jumps from the replica's scalar generator
inline constexpr std::uint64_t dsmc_scalar = 0;  ///< initial velocities; the ziggurats' rare further attempts
inline constexpr std::uint64_t dsmc_bulk_lane0 = 1;  ///< bulk words, normals and exponentials, lane 0
inline constexpr std::uint64_t dsmc_bulk_lanes = 4;  ///< lanes 0..3: ids dsmc_bulk_lane0 + L

/// The registry itself.
inline constexpr std::array<Stream, 7> all = {{
    {"md.initial", Variant::Xoshiro256ss, md_initial, "lattice-site choice, then initial velocities"},
    {"md.forcing", Variant::Xoshiro256ss, md_forcing, "kick times, kicked pairs or subsets, kick vectors"},
    {"dsmc.scalar", Variant::Xoshiro256pp, dsmc_scalar,
     "initial velocities, then the ziggurats' further attempts"},
    {"dsmc.bulk.lane0", Variant::Xoshiro256pp, dsmc_bulk_lane0 + 0,
     "pair indices, uniforms, normals, exponentials"},
    {"dsmc.bulk.lane1", Variant::Xoshiro256pp, dsmc_bulk_lane0 + 1,
     "pair indices, uniforms, normals, exponentials"},
    {"dsmc.bulk.lane2", Variant::Xoshiro256pp, dsmc_bulk_lane0 + 2,
     "pair indices, uniforms, normals, exponentials"},
    {"dsmc.bulk.lane3", Variant::Xoshiro256pp, dsmc_bulk_lane0 + 3,
     "pair indices, uniforms, normals, exponentials"},
}};

}  // namespace granular::core::stream
