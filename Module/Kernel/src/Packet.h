// VolumeOptics kernel (internal): ray packets -- eight rays at a time through one SIMD
// loop, for the setting that dominates interactive use.
//
// Covered: a scalar volume seen through a transfer function, emission + absorption or
// absorption only, trilinear, the equidistant traversal, one-sample rules (midpoint,
// Riemann) and the pre-integrated rule (one lookup per piece end), front to back, no clipping (Packetable()). Everything else takes the ray-by-ray
// loop. Each lane of the packet is one ray and computes, piece for piece, exactly what
// the ray-by-ray loop computes for that ray (the same lattice, the same occupied runs
// from its own block walk, the same operations in the same precision, the same
// termination), so a pixel has the same bits whichever path, packet or lane it took.
// Lanes are independent: a lane whose ray ends (it left the volume or terminated) takes
// the next ray of the stream, so no lane idles while rays remain.
#pragma once

#include "Batch.h"
#include "ClassifiedOptics.h"
#include "Traversal.h"

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace vo
{
namespace detail
{

/// One ray of a packet stream: o + t d in index space over its visible range [T0, T1],
/// with the lattice anchor (EquidistantLattice's eyeDistance).
struct PacketRay
{
  double Origin[3], Direction[3];
  double EyeDistance, T0, T1;
};

/// What a ray's compositing ends with (Compositor's state).
struct PacketResult
{
  double Radiance[3], Transmittance, Opacity;
};

/// Whether a point p (index space) of the regular-step fast path lies in a block that
/// `occupancy` (null: none) marks empty. A one-sample piece there adds exactly nothing
/// (Occupancy: transmittance 1, radiance 0; the trilinear cell of p, int(p) per axis, is
/// one of its block's cells), so the fast path skips it without reading the volume: the
/// partial pieces where rays enter and leave the box are mostly such, and their reads
/// miss the cache.
template <class Grid>
inline bool InEmptyBlock(const Occupancy<Grid>* occupancy, const float p[3])
{
  if (!occupancy)
  {
    return false;
  }
  const int* nb = occupancy->Blocks().BlockCounts();
  int b[3];
  for (int a = 0; a < 3; ++a)
  {
    const int i = static_cast<int>(std::floor(p[a] / static_cast<float>(Grid::BlockCells)));
    b[a] = i < 0 ? 0 : (i > nb[a] - 1 ? nb[a] - 1 : i);
  }
  return !occupancy->Occupied(b);
}

/// Whether the packet path covers model M with rule R (the rest of the conditions is the
/// caller's: trilinear, equidistant, front to back, no clipping, the AVX2 view).
template <OpticalModel M, Quadrature R>
constexpr bool Packetable()
{
  return M != OpticalModel::EmissionOnly &&
    (R == Quadrature::Midpoint || R == Quadrature::Riemann || R == Quadrature::Preintegrated);
}

/// Integrates rays[0, n) (equidistant pieces of length `step`, blocks skipped by
/// `occupancy` if not null, termination below transmittance `cutoff`) into results[0, n);
/// returns the pieces integrated. With AVX2: call only if CpuHasAvx2() and the view is
/// trilinear-ready (TransferFunctionMedium::PacketView()).
template <OpticalModel M, Quadrature R>
std::int64_t TransferFunctionPacketsAvx2(const TransferFunctionView& view,
  const Occupancy<ScalarVolume>* occupancy, double step, double cutoff, const PacketRay* rays,
  std::size_t n, PacketResult* results);

/// The same for pre-classified voxels on the regular-step path (ClassifiedMedium::
/// PacketView(): emission + absorption or absorption only, as above): full steps by
/// ClassifiedStepOptics eight lanes at a time, partial pieces by the medium's Piece.
template <OpticalModel M, Quadrature R>
std::int64_t ClassifiedPacketsAvx2(const ClassifiedView& view, const Occupancy<ClassifiedVolume>* occupancy,
  double step, double cutoff, const PacketRay* rays, std::size_t n, PacketResult* results);

/// The packet loop of a medium's view (PacketRows).
template <OpticalModel M, Quadrature R>
std::int64_t PacketsAvx2(const TransferFunctionView& view, const Occupancy<ScalarVolume>* occupancy,
  double step, double cutoff, const PacketRay* rays, std::size_t n, PacketResult* results)
{
  return TransferFunctionPacketsAvx2<M, R>(view, occupancy, step, cutoff, rays, n, results);
}
template <OpticalModel M, Quadrature R>
std::int64_t PacketsAvx2(const ClassifiedView& view, const Occupancy<ClassifiedVolume>* occupancy,
  double step, double cutoff, const PacketRay* rays, std::size_t n, PacketResult* results)
{
  return ClassifiedPacketsAvx2<M, R>(view, occupancy, step, cutoff, rays, n, results);
}

} // namespace detail
} // namespace vo
