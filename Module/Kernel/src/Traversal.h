// VolumeOptics kernel (internal): how a ray is cut into pieces -- the equidistant lattice,
// the occupied intervals of empty-space skipping.
#pragma once

#include "vo/Clipping.h"
#include "vo/Render.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace vo
{
namespace detail
{

/// A part [T0, T1] of a ray where the medium may be non-empty.
struct Interval
{
  double T0, T1;
};

/// Which blocks of the volume can contribute: the medium decides from a block's value
/// range (for a TF, whether any entry that range can reach has nonzero extinction). Samples
/// in an empty block would add exactly nothing (transmittance 1, radiance 0), so skipping
/// them changes no bit of the image.
template <class Grid>
class Occupancy
{
public:
  template <class Medium>
  Occupancy(const Grid& volume, const Medium& medium)
    : Volume(&volume)
  {
    const int* nb = volume.BlockCounts();
    const std::int64_t count = static_cast<std::int64_t>(nb[0]) * nb[1] * nb[2];
    this->Flags.resize(count);
    for (std::int64_t b = 0; b < count; ++b)
    {
      const float lo = volume.BlockMin(b), hi = volume.BlockMax(b);
      // A block of only NaN points (lo > hi) is empty space.
      this->Flags[b] = lo <= hi && medium.MayContribute(lo, hi);
    }
  }

  bool Occupied(const int b[3]) const
  {
    const int* nb = this->Volume->BlockCounts();
    return this->Flags[b[0] + static_cast<std::int64_t>(nb[0]) * (b[1] + static_cast<std::int64_t>(nb[1]) * b[2])];
  }
  const Grid& Blocks() const { return *this->Volume; }

private:
  const Grid* Volume;
  std::vector<unsigned char> Flags;
};

/// The occupied parts of a ray range [t0, t1], in order, adjacent ones merged, produced
/// lazily by a 3-D DDA over the blocks (ray o + t d in index space): a ray that stops
/// early (termination) walks no further blocks.
template <class Grid>
class OccupiedIntervals
{
public:
  /// occupancy null: the whole range is one interval.
  OccupiedIntervals(const Occupancy<Grid>* occupancy, Vec3 o, Vec3 d, double t0, double t1)
    : Occ(occupancy)
    , O(o)
    , D(d)
    , T(t0)
    , T1(t1)
  {
    if (!occupancy)
    {
      return;
    }
    const int* nb = occupancy->Blocks().BlockCounts();
    this->MaxSteps = nb[0] + nb[1] + nb[2] + 3;
    for (int a = 0; a < 3; ++a)
    {
      const double p = o[a] + t0 * d[a];
      this->B[a] = std::clamp(static_cast<int>(std::floor(p / Size)), 0, nb[a] - 1);
      this->Step[a] = d[a] > 0 ? 1 : (d[a] < 0 ? -1 : 0);
      this->TNext[a] = this->Step[a] == 0 ? std::numeric_limits<double>::infinity() : this->Crossing(a, this->B[a]);
      this->TAfter[a] = this->Step[a] == 0 ? this->TNext[a] : this->Crossing(a, this->B[a] + this->Step[a]);
    }
  }

  /// The next occupied interval; false when the range is exhausted.
  bool Next(Interval& out)
  {
    if (!this->Occ)
    {
      out = { this->T, this->T1 };
      const bool first = this->T < this->T1;
      this->T = this->T1;
      return first;
    }
    bool open = false;
    const int* nb = this->Occ->Blocks().BlockCounts();
    while (this->T < this->T1 && this->Steps < this->MaxSteps)
    {
      const int a = this->TNext[0] < this->TNext[1] ? (this->TNext[0] < this->TNext[2] ? 0 : 2)
                                                    : (this->TNext[1] < this->TNext[2] ? 1 : 2);
      const double exit = std::min(this->TNext[a], this->T1);
      const bool occupied = this->Occ->Occupied(this->B) && exit > this->T;
      if (occupied)
      {
        if (!open)
        {
          out.T0 = this->T;
          open = true;
        }
        out.T1 = exit;
      }
      // Advance into the next block.
      this->T = exit;
      ++this->Steps;
      this->B[a] += this->Step[a];
      if (this->B[a] < 0 || this->B[a] >= nb[a])
      {
        this->T = this->T1;
      }
      else
      {
        // The crossing out of the new block was computed a block ahead: the division is
        // off the walk's critical path.
        this->TNext[a] = this->TAfter[a];
        this->TAfter[a] = this->Crossing(a, this->B[a] + this->Step[a]);
      }
      if (open && !occupied)
      {
        return true;
      }
    }
    return open;
  }

private:
  static constexpr double Size = Grid::BlockCells;
  /// Where the ray leaves block b along axis a: from the origin, not by accumulation, so
  /// boundaries stay where the grid has them.
  double Crossing(int a, int b) const
  {
    return ((this->Step[a] > 0 ? b + 1 : b) * Size - this->O[a]) / this->D[a];
  }

  const Occupancy<Grid>* Occ;
  Vec3 O, D;
  double T, T1;
  int B[3] = { 0, 0, 0 }, Step[3] = { 0, 0, 0 };
  double TNext[3] = { 0, 0, 0 };  // where the ray leaves block B along each axis
  double TAfter[3] = { 0, 0, 0 }; // where it leaves the next block along that axis
  int Steps = 0, MaxSteps = 0;
};

/// The equidistant lattice of a ray range [t0, t1]: distances k * step from the eye (k
/// integer; `eyeDistance` is the eye's distance to t = 0, plus any jitter), so samples
/// move neither with the volume nor with the clipping planes. Interior pieces are full
/// steps [At(k), At(k + 1)]; positions come from the integer k, never from a running sum.
class EquidistantLattice
{
public:
  EquidistantLattice(double t0, double t1, double eyeDistance, double step)
    : T0(t0)
    , T1(t1)
    , Eye(eyeDistance)
    , Step(step)
  {
    const double first = std::floor((t0 + eyeDistance) / step) + 1.0; // strictly after t0
    const double last = std::ceil((t1 + eyeDistance) / step) - 1.0;   // strictly before t1
    this->Partial = first > last; // no lattice point inside: one partial piece [t0, t1]
    if (!this->Partial)
    {
      this->K0 = static_cast<std::int64_t>(first);
      this->K1 = static_cast<std::int64_t>(last);
    }
  }

  double At(std::int64_t k) const { return static_cast<double>(k) * this->Step - this->Eye; }
  /// Full steps [At(k), At(k + 1)], k in [kb, ke), that meet the closed interval i.
  void StepsMeeting(const Interval& i, std::int64_t& kb, std::int64_t& ke) const
  {
    kb = std::max(this->K0, static_cast<std::int64_t>(std::ceil((i.T0 + this->Eye) / this->Step)) - 1);
    ke = std::min(this->K1, static_cast<std::int64_t>(std::floor((i.T1 + this->Eye) / this->Step)) + 1);
  }

  double T0, T1, Eye, Step;
  bool Partial = false;
  std::int64_t K0 = 0, K1 = 0; // the first and last lattice points inside (t0, t1)
};

/// The pieces of a front-to-back equidistant traversal, produced lazily (a ray that
/// stops early asks for no more): the first partial piece [t0, At(k0)], then the full
/// steps that overlap an occupied interval (closed; drawn from `intervals.Next()`, in
/// order) as runs of consecutive k, each step once, then the last partial piece
/// [At(k1), t1]. Partial pieces are always produced (they may be slivers, b <= a).
/// Every evaluation point of any quadrature in an occupied region is visited.
template <class Intervals>
class EquidistantWalk
{
public:
  /// Either one piece [A, B] or the full steps k in [KBegin, KEnd) (non-empty).
  struct Piece
  {
    bool Run;
    double A, B;
    std::int64_t KBegin, KEnd;
  };

  EquidistantWalk(const EquidistantLattice& lattice, Intervals& intervals)
    : Lattice(lattice)
    , Occupied(&intervals)
    , NextStep(lattice.K0)
  {
  }

  const EquidistantLattice& Steps() const { return this->Lattice; }

  /// The next piece or run; false when the range is exhausted.
  bool Next(Piece& out)
  {
    const EquidistantLattice& l = this->Lattice;
    switch (this->Stage)
    {
      case 0:
        this->Stage = l.Partial ? 3 : 1;
        out = { false, l.T0, l.Partial ? l.T1 : l.At(l.K0), 0, 0 };
        return true;
      case 1:
        for (Interval i; this->Occupied->Next(i);)
        {
          std::int64_t kb, ke;
          l.StepsMeeting(i, kb, ke);
          kb = std::max(kb, this->NextStep); // steps before NextStep were produced
          this->NextStep = std::max(this->NextStep, ke);
          if (kb < ke)
          {
            out = { true, 0, 0, kb, ke };
            return true;
          }
        }
        this->Stage = 2;
        [[fallthrough]];
      case 2:
        this->Stage = 3;
        out = { false, l.At(l.K1), l.T1, 0, 0 };
        return true;
      default:
        return false;
    }
  }

private:
  EquidistantLattice Lattice;
  Intervals* Occupied;
  std::int64_t NextStep;
  int Stage = 0; // 0: first partial piece, 1: runs, 2: last partial piece, 3: done
};

/// Equidistant traversal (EquidistantLattice, EquidistantWalk) of the ray range [t0, t1]
/// in compositing order O: each piece goes to visit(a, b); visiting stops when it returns
/// false. `scratch` holds the intervals for back to front (reused across rays: no
/// allocation per ray).
template <CompositingOrder O, class Intervals, class Visit>
void ForEachEquidistantSegment(double t0, double t1, double eyeDistance, double step,
  Intervals& intervals, std::vector<Interval>& scratch, Visit&& visit)
{
  const EquidistantLattice lattice(t0, t1, eyeDistance, step);
  if constexpr (O == CompositingOrder::FrontToBack)
  {
    EquidistantWalk<Intervals> walk(lattice, intervals);
    for (typename EquidistantWalk<Intervals>::Piece p; walk.Next(p);)
    {
      if (!p.Run)
      {
        if (!visit(p.A, p.B))
        {
          return;
        }
        continue;
      }
      for (std::int64_t k = p.KBegin; k < p.KEnd; ++k)
      {
        if (!visit(lattice.At(k), lattice.At(k + 1)))
        {
          return;
        }
      }
    }
  }
  else
  {
    if (lattice.Partial)
    {
      visit(t0, t1);
      return;
    }
    const std::int64_t k0 = lattice.K0, k1 = lattice.K1;
    visit(lattice.At(k1), t1);
    std::vector<Interval>& all = scratch; // back to front needs them from the far end
    all.clear();
    for (Interval i; intervals.Next(i);)
    {
      all.push_back(i);
    }
    std::int64_t next = k1; // steps at or after `next` were visited
    for (auto i = all.rbegin(); i != all.rend(); ++i)
    {
      std::int64_t kb, ke;
      lattice.StepsMeeting(*i, kb, ke);
      for (std::int64_t k = std::min(ke, next) - 1; k >= kb; --k)
      {
        visit(lattice.At(k), lattice.At(k + 1));
      }
      next = std::min(next, kb);
    }
    visit(t0, lattice.At(k0));
  }
}

/// The ray parameters in (t0, t1) where the ray o + t d (index space) crosses a grid
/// plane x_a = k + offset of any axis, sorted: offset 0 gives the cell faces, 1/2 the
/// faces of the points' own (nearest-neighbour) cells.
inline void GridPlaneCrossings(
  Vec3 o, Vec3 d, double t0, double t1, double offset, std::vector<double>& cuts)
{
  cuts.clear();
  for (int a = 0; a < 3; ++a)
  {
    if (d[a] == 0)
    {
      continue;
    }
    const std::size_t begin = cuts.size();
    const double x0 = o[a] + t0 * d[a] - offset, x1 = o[a] + t1 * d[a] - offset;
    const double lo = std::min(x0, x1), hi = std::max(x0, x1);
    const auto kFirst = static_cast<std::int64_t>(std::floor(lo)) + 1;
    const auto kLast = static_cast<std::int64_t>(std::ceil(hi)) - 1;
    for (std::int64_t k = kFirst; k <= kLast; ++k)
    {
      const double t = (static_cast<double>(k) + offset - o[a]) / d[a];
      if (t > t0 && t < t1)
      {
        cuts.push_back(t);
      }
    }
    if (d[a] < 0)
    {
      std::reverse(cuts.begin() + begin, cuts.end());
    }
    std::inplace_merge(cuts.begin(), cuts.begin() + begin, cuts.end());
  }
}

/// Grid-walk traversal: the pieces of [t0, t1] between consecutive plane crossings, in
/// compositing order; a piece that meets no occupied interval (closed) is skipped.
template <CompositingOrder O, class Visit>
void ForEachGridPiece(double t0, double t1, const std::vector<double>& cuts,
  const std::vector<Interval>& intervals, Visit&& visit)
{
  const std::size_t n = cuts.size() + 1, m = intervals.size();
  auto bounds = [&](std::size_t p, double& a, double& b) {
    a = p == 0 ? t0 : cuts[p - 1];
    b = p == n - 1 ? t1 : cuts[p];
  };
  double a, b;
  if constexpr (O == CompositingOrder::FrontToBack)
  {
    std::size_t i = 0; // intervals before i end before every remaining piece
    for (std::size_t p = 0; p < n; ++p)
    {
      bounds(p, a, b);
      while (i < m && intervals[i].T1 < a)
      {
        ++i;
      }
      if (i < m && intervals[i].T0 <= b && !visit(a, b))
      {
        return;
      }
    }
  }
  else
  {
    std::size_t j = m; // intervals from j on start after every remaining piece
    for (std::size_t p = n; p-- > 0;)
    {
      bounds(p, a, b);
      while (j > 0 && intervals[j - 1].T0 > b)
      {
        --j;
      }
      if (j > 0 && intervals[j - 1].T1 >= a)
      {
        visit(a, b);
      }
    }
  }
}

/// The visible parts of the ray range [t0, t1], in ray order, into `out` (cleared): the
/// range cut by the clipping half-spaces (on the world ray wo + t wd) and by the cropping
/// regions (on the same ray in index space, o + t d: the parameter t is shared). Entry and
/// exit points are the exact plane crossings. With nothing active, out = { [t0, t1] }.
inline void VisibleRanges(const Clipping& clip, Vec3 wo, Vec3 wd, Vec3 o, Vec3 d, double t0,
  double t1, std::vector<Interval>& out)
{
  out.clear();
  for (const ClipPlane& plane : clip.Planes)
  {
    // Normal . (x(t) - Origin) = f0 + t fd >= 0 is kept.
    const double f0 = Dot(plane.Normal, wo - plane.Origin), fd = Dot(plane.Normal, wd);
    if (fd == 0)
    {
      if (!(f0 >= 0))
      {
        return; // parallel and outside
      }
      continue;
    }
    const double t = -f0 / fd;
    if (fd > 0)
    {
      t0 = std::max(t0, t);
    }
    else
    {
      t1 = std::min(t1, t);
    }
  }
  if (!(t1 > t0))
  {
    return;
  }
  const CroppingRegions& crop = clip.Cropping;
  if (!crop.Enabled)
  {
    out.push_back({ t0, t1 });
    return;
  }
  // Cut at the six cropping planes; within a cut piece the region is constant, so its
  // middle decides whether the piece is visible.
  double cuts[8];
  int n = 0;
  cuts[n++] = t0;
  for (int a = 0; a < 3; ++a)
  {
    for (int side = 0; side < 2; ++side)
    {
      if (d[a] != 0)
      {
        const double t = (crop.Planes[2 * a + side] - o[a]) / d[a];
        if (t > t0 && t < t1)
        {
          cuts[n++] = t;
        }
      }
    }
  }
  std::sort(cuts + 1, cuts + n);
  cuts[n++] = t1;
  for (int k = 0; k + 1 < n; ++k)
  {
    const double a = cuts[k], b = cuts[k + 1];
    if (!(b > a))
    {
      continue;
    }
    const double m = 0.5 * (a + b);
    int region = 0, weight = 1;
    for (int axis = 0; axis < 3; ++axis, weight *= 3)
    {
      const double x = o[axis] + m * d[axis];
      region += weight * (x < crop.Planes[2 * axis] ? 0 : x <= crop.Planes[2 * axis + 1] ? 1 : 2);
    }
    if (!(crop.Flags >> region & 1))
    {
      continue;
    }
    if (!out.empty() && out.back().T1 == a)
    {
      out.back().T1 = b; // adjacent visible regions form one range
    }
    else
    {
      out.push_back({ a, b });
    }
  }
}

} // namespace detail
} // namespace vo
