// VolumeOptics kernel (internal): what a piece of ray does to light -- the optical models
// per segment, the two media (transfer function or pre-classified voxels), compositing.
#pragma once

#include "Batch.h"
#include "ClassifiedOptics.h"
#include "Preintegration.h"
#include "vo/Render.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace vo
{
namespace detail
{

/// The optics of a piece of length l from the media at its two ends: optical depth by the
/// trapezoid rule (exact for linear extinction), source radiance the extinction-weighted
/// mean of the end colours, emitted as from a constant medium -- exact for constant media,
/// second order otherwise, and bounded by the brightest end colour for any step.
template <OpticalModel M>
SegmentOptics TrapezoidOptics(const MediumSample& a, const MediumSample& b, double l)
{
  SegmentOptics s;
  if constexpr (M == OpticalModel::EmissionOnly)
  {
    for (int c = 0; c < 3; ++c)
    {
      s.Radiance[c] = SaturatedFloat(
        0.5 * l * (static_cast<double>(a.Glow) * a.Color[c] + static_cast<double>(b.Glow) * b.Color[c]));
    }
  }
  else
  {
    const double sum = static_cast<double>(a.Extinction) + b.Extinction;
    const double x = 0.5 * sum * l;
    s.Transmittance = std::exp(-x);
    s.Opacity = -std::expm1(-x);
    if constexpr (M == OpticalModel::EmissionAbsorption)
    {
      if (sum > 0)
      {
        for (int c = 0; c < 3; ++c)
        {
          const double mean = (a.Extinction * static_cast<double>(a.Color[c]) +
                                b.Extinction * static_cast<double>(b.Color[c])) / sum;
          s.Radiance[c] = SaturatedFloat(mean * s.Opacity);
        }
      }
    }
  }
  return s;
}

/// Radiance, transmittance and opacity along one ray, composited segment by segment in
/// double precision (a float product of 1e6 factors near 1 drifts by percent). The
/// opacity A is accumulated from the segments' own opacities (sums of positive terms),
/// not taken as 1 - T: for a nearly transparent ray 1 - T keeps only the digits of T's
/// rounding (tau = 1e-10 over 1e5 steps: 2% off), A keeps double precision.
template <OpticalModel M, CompositingOrder O>
struct Compositor
{
  static constexpr bool Emits = M != OpticalModel::AbsorptionOnly;
  static constexpr bool Absorbs = M != OpticalModel::EmissionOnly;

  double L[3] = { 0, 0, 0 };
  double T = 1.0;
  double A = 0.0;

  /// The pixel: premultiplied RGBA (radiance saturated at FLT_MAX, so that it is finite
  /// for every finite input) and the transmittance.
  void Write(float rgba[4], float& transmittance) const
  {
    for (int c = 0; c < 3; ++c)
    {
      rgba[c] = SaturatedFloat(this->L[c]);
    }
    rgba[3] = static_cast<float>(std::min(this->A, 1.0));
    transmittance = static_cast<float>(this->T);
  }

  /// Adds the next segment; returns false once the rest of the ray cannot matter.
  bool Add(const SegmentOptics& s, double cutoff)
  {
    if constexpr (O == CompositingOrder::FrontToBack)
    {
      if constexpr (Emits)
      {
        for (int c = 0; c < 3; ++c)
        {
          this->L[c] += this->T * s.Radiance[c];
        }
      }
      if constexpr (Absorbs)
      {
        this->A += this->T * s.Opacity;
        this->T *= s.Transmittance;
        return this->T > cutoff;
      }
      return true;
    }
    else
    {
      for (int c = 0; c < 3; ++c)
      {
        if constexpr (Absorbs)
        {
          this->L[c] *= s.Transmittance;
        }
        if constexpr (Emits)
        {
          this->L[c] += s.Radiance[c];
        }
      }
      if constexpr (Absorbs)
      {
        this->A = s.Opacity + s.Transmittance * this->A;
        this->T *= s.Transmittance;
      }
      return true;
    }
  }
};

/// A scalar volume seen through a transfer function (post-classification: interpolate
/// the field, then classify the sample).
template <OpticalModel M, Interpolation I>
class TransferFunctionMedium
{
public:
  using Grid = ScalarVolume;
  static constexpr OpticalModel Model = M;
  /// One-sample pieces go through Pieces(), a batch at a time.
  static constexpr bool Batched = true;
  /// Whether whole rays may go through the packet path (Packet.h), see PacketView().
  static constexpr bool Packets = I == Interpolation::Trilinear;

  /// simd: evaluate batches with AVX2 if the CPU has it (same bits either way).
  /// regularStep > 0 (world units): build the regular-step table for that step
  /// (RenderSettings::RegularStepTable; emission + absorption and absorption only).
  /// preintegrated: build the pre-integrated rule's RunningTable (64 bytes per entry).
  TransferFunctionMedium(const ScalarVolume& v, const TransferFunctionTable& tf, bool simd = false,
    double regularStep = 0.0, bool preintegrated = false)
    : Volume(v)
    , Tf(tf)
  {
    if (preintegrated && tf.Size() >= 2)
    {
      this->Running = RunningTable::Of<M>(tf);
    }
    const int n = tf.Size();
    this->Nonzero.assign(n + 1, 0); // prefix counts of entries with extinction > 0
    for (int i = 0; i < n; ++i)
    {
      this->Nonzero[i + 1] = this->Nonzero[i] + (tf.Entry(i).Extinction > 0.f);
    }
    if constexpr (I == Interpolation::Trilinear)
    {
      this->Quads = v.CornerQuads();
    }
    const int* dims = v.Dimensions();
    const double points = static_cast<double>(dims[0]) * dims[1] * dims[2];
    if (M != OpticalModel::EmissionOnly && regularStep > 0 && n >= 2)
    {
      this->BuildStepTable(regularStep);
    }
    this->Simd = simd && CpuHasAvx2() && points < 2147483648.0 && n >= 2;
    if (this->Simd)
    {
      this->BuildView();
    }
  }

  const Grid& Volume;

  void Pieces(const PieceBatch& in, BatchOptics& out) const
  {
#if VO_KERNEL_HAS_AVX2
    if (this->Simd)
    {
      TransferFunctionPiecesAvx2<M, I>(this->View, in, out);
      return;
    }
#endif
    for (int k = 0; k < in.Count; ++k)
    {
      float p[3];
      in.Position(k, p);
      out.Set(k, this->Piece(p, in.Length[k]));
    }
  }

  /// The table and volume as the packet path reads them, or null where it does not run
  /// (no AVX2, or the SIMD path switched off).
  const TransferFunctionView* PacketView() const { return this->Simd ? &this->View : nullptr; }

  /// The interpolated scalar at p (from the corner layout where the volume has one: the
  /// same bits, fewer cache lines).
  VO_INLINE float ScalarAt(const float p[3]) const
  {
    if constexpr (I == Interpolation::Trilinear)
    {
      if (this->Quads)
      {
        return this->Volume.TrilinearFromCorners(this->Quads, p);
      }
    }
    return this->Volume.template Scalar<I>(p);
  }
  VO_INLINE MediumSample At(const float p[3]) const { return this->Tf.Lookup(this->ScalarAt(p)); }
  /// The medium at p, constant over a piece of the given length. Reads only the table
  /// fields model M uses (the hot path of every renderer setting but the trapezoid).
  VO_INLINE SegmentOptics Piece(const float p[3], double length) const
  {
    int i;
    float w;
    SegmentOptics s;
    if (!SplitTableCoordinate(this->Tf.Coordinate(this->ScalarAt(p)), this->Tf.Size(), i, w))
    {
      return s; // NaN: empty space
    }
    const MediumSample& a = this->Tf.Entry(i);
    const MediumSample& b = this->Tf.Entry(i + 1);
    const float density = M == OpticalModel::EmissionOnly ? a.Glow + w * (b.Glow - a.Glow)
                                                          : a.Extinction + w * (b.Extinction - a.Extinction);
    double colour[3];
    for (int c = 0; c < 3; ++c)
    {
      colour[c] = M == OpticalModel::AbsorptionOnly ? 0.0 : a.Color[c] + w * (b.Color[c] - a.Color[c]);
    }
    PieceOptics<M>(density * length, colour, s.Transmittance, s.Opacity, s.Radiance);
    return s;
  }
  /// The analytic integrator: the scalar taken linear between the piece's ends pa and pb,
  /// the table integrated along it by PreintegratedOptics (exact when the piece crosses
  /// few table entries, bounded cost and error otherwise). Exact for fields linear along
  /// the piece (linear fields; axis-aligned rays in cells of a trilinear one) up to that.
  /// The ends are given by their table coordinates (AnalyticEnd): consecutive pieces
  /// share an end, so the renderer looks each one up once.
  SegmentOptics Analytic(float xa, float xb, double length) const
  {
    if (!(xa == xa) || !(xb == xb))
    {
      return {}; // a piece touching a NaN voxel is empty space
    }
    return PreintegratedOptics<M>(this->Tf, xa, xb, length);
  }
  /// The table coordinate of the scalar at a piece end p (NaN stays NaN).
  VO_INLINE float AnalyticEnd(const float p[3]) const { return this->Tf.Coordinate(this->ScalarAt(p)); }
  /// The pre-integrated rule (Quadrature::Preintegrated): the scalar linear between the
  /// piece's ends, the table integrated along it as one part from the running integrals
  /// at the ends (OnePartOptics; exact depth, bounded source error). Ends as for Analytic:
  /// looked up once for the two pieces that share them (PreintegratedEnd).
  VO_INLINE SegmentOptics Preintegrated(const RunningEnd& a, const RunningEnd& b, double length) const
  {
    return OnePartOptics<M>(this->Running, a, b, length);
  }
  /// A piece end of the pre-integrated rule: coordinate and running integrals at p.
  VO_INLINE RunningEnd PreintegratedEnd(const float p[3]) const
  {
    return RunningEndAt<M>(this->Running, this->AnalyticEnd(p));
  }

  /// Whether full steps take the regular-step path (ClassifiedMedium has the same).
  bool RegularSteps() const { return this->StepEntries != nullptr; }
  /// A full lattice step at p from the regular-step table: its optical depth and colour
  /// linear between entries (what the packet loop's Classify8 computes from it), then
  /// StepOptics: the step's transmittance and opacity-weighted colour.
  VO_INLINE void Step(const float p[3], float& transmittance, float weighted[3]) const
  {
    int i;
    float w;
    float fields[4] = { 0.f, 0.f, 0.f, 0.f }; // NaN: empty space, tau = 0, exactly nothing
    if (SplitTableCoordinate(this->Tf.Coordinate(this->ScalarAt(p)), this->Tf.Size(), i, w))
    {
      const float* e = this->StepEntries + TransferFunctionView::EntryFloats * static_cast<std::size_t>(i);
      for (int f = 0; f < 4; ++f)
      {
        fields[f] = e[f] + w * (e[4 + f] - e[f]);
      }
    }
    float opacity;
    StepOptics(fields[0], fields + 1, transmittance, opacity, weighted);
  }

  /// Whether scalars in [lo, hi] can meet a TF entry of nonzero extinction, counting the
  /// neighbours that linear table interpolation reads.
  bool MayContribute(float lo, float hi) const
  {
    const int n = this->Tf.Size();
    const int i0 = static_cast<int>(std::floor(this->Tf.Coordinate(lo)));
    const int i1 = std::min(static_cast<int>(std::ceil(this->Tf.Coordinate(hi))), n - 1);
    return this->Nonzero[i1 + 1] - this->Nonzero[i0] > 0;
  }
  double MaxSourceRadiance() const
  {
    return M == OpticalModel::AbsorptionOnly ? 0.0 : this->Tf.MaxSourceRadiance();
  }

private:
  /// A table in the TransferFunctionView layout into `storage`: for each entry the four
  /// fields(entry), 16-byte aligned, one float vector of padding after the last.
  template <class Fields>
  const float* BuildEntries(std::vector<float>& storage, Fields&& fields) const
  {
    constexpr int F = TransferFunctionView::EntryFloats;
    const int n = this->Tf.Size();
    storage.assign(F * static_cast<std::size_t>(n) + 2 * F, 0.f); // + F: room to align, + F: padding
    float* table = storage.data();
    table += (F - (reinterpret_cast<std::uintptr_t>(table) / sizeof(float)) % F) % F;
    for (int i = 0; i < n; ++i)
    {
      fields(this->Tf.Entry(i), table + F * i);
    }
    return table;
  }

  /// The regular-step table for full steps of `step` world units: per entry the optical
  /// depth of a step through that entry's medium, tau_i = sigma_i step (double, rounded
  /// once), and the colour C_i; for absorption only, colour 0. A step interpolates tau and
  /// C linearly between entries, as the exact path interpolates sigma and C, and takes
  /// 1 - exp(-tau) per sample (StepOptics, ExpNegative): no table-spacing term. What is left
  /// against the exact path (TransferFunctionMedium::Piece, double optics), per step:
  /// - tau: the rounding of tau_a and tau_b (2^-24 tau_max each, tau_max the larger of the
  ///   two entries') and the float lerp's three roundings (3 2^-24 tau_max), against the
  ///   exact path's own float lerp of sigma and its product with the length (4 2^-24
  ///   tau_max): |dtau| <= 9 2^-24 tau_max; the opacity moves by exp(-tau) |dtau| <= that.
  /// - ExpNegative: 5.2 2^-24 exp(-tau), and 1 - exp(-tau)'s rounding (2^-24): the
  ///   transmittance and opacity are off by at most (9 tau_max + 6.2) 2^-24 together.
  /// - the colour: its lerp against the exact path's (2 x 3 roundings, 6 2^-24 C_max)
  ///   and the product with the opacity (2^-24): |d(alpha C)| <= C_max |d alpha| +
  ///   7 2^-24 C_max.
  /// Then float compositing (StepCompositor: 3 roundings per step in T and in each L, so
  /// after n steps T is off by at most about 3 n 2^-24 relative) and the positions p0 + j
  /// dp (about 2^-23 of the box size; StepPoint), whose effect goes through the field's
  /// gradient and the TF's slope. On a TF that jumps between two entries all of this stays
  /// at the float level: Packets.RegularStepTableOnAJumpingTableIsTheExactPathToFloat.
  void BuildStepTable(double step)
  {
    this->StepEntries = this->BuildEntries(this->StepStorage, [step](const MediumSample& m, float* out) {
      out[0] = SaturatedFloat(static_cast<double>(m.Extinction) * step);
      for (int c = 0; c < 3; ++c)
      {
        out[1 + c] = M == OpticalModel::EmissionAbsorption ? m.Color[c] : 0.f;
      }
    });
  }

  /// The table as the SIMD path reads it (TransferFunctionView).
  void BuildView()
  {
    this->View.Entries = this->BuildEntries(this->Entries, [](const MediumSample& m, float* out) {
      out[0] = M == OpticalModel::EmissionOnly ? m.Glow : m.Extinction;
      for (int c = 0; c < 3; ++c)
      {
        out[1 + c] = m.Color[c];
      }
    });
    this->View.StepEntries = this->StepEntries;
    const int n = this->Tf.Size();
    const int* dims = this->Volume.Dimensions();
    this->View.Values = this->Volume.Data();
    for (int a = 0; a < 3; ++a)
    {
      this->View.Dims[a] = dims[a];
    }
    this->View.StrideY = dims[0];
    this->View.StrideZ = dims[0] * dims[1];
    this->View.HalveValues = this->Volume.InterpolatesHalved();
    if constexpr (I == Interpolation::Trilinear)
    {
      this->View.Quads = this->Quads;
    }
    this->View.Map = this->Tf.CoordinateMap();
    this->View.Running = &this->Running;
    this->View.Size = n;
  }

  const TransferFunctionTable& Tf;
  RunningTable Running; // the pre-integrated rule's table, empty unless asked for
  std::vector<int> Nonzero;
  const std::int16_t* Quads = nullptr; // Volume.CornerQuads() for trilinear, or null
  bool Simd = false;
  std::vector<float> Entries;
  std::vector<float> StepStorage; // holds StepEntries
  const float* StepEntries = nullptr;
  TransferFunctionView View;
};

/// Levoy's pre-classified voxels: opacity-weighted colour and opacity interpolated, the
/// colour recovered as (alpha C) / alpha, the opacity (per unit distance u) corrected
/// for the segment length. With the regular-step path (RenderSettings::RegularStepTable)
/// every full lattice step takes the float correction (ClassifiedStepOptics: no log1p,
/// exp, expm1 per sample), eight rays at a time with AVX2 (Packet.h).
template <OpticalModel M, Interpolation I>
class ClassifiedMedium
{
public:
  using Grid = ClassifiedVolume;
  static constexpr OpticalModel Model = M;
  /// No batch evaluator for the exact optics (log1p and exp per sample have no
  /// bit-identical vector form here), and batching alone made this medium 15-20% slower:
  /// piece by piece; the regular-step path has its own loops.
  static constexpr bool Batched = false;
  /// Whether whole rays may go through the packet path (Packet.h), see PacketView().
  static constexpr bool Packets = I == Interpolation::Trilinear;

  /// regularStep > 0 (world units): full steps of that length take the regular-step path
  /// (emission + absorption and absorption only); simd: with AVX2 packets where the CPU
  /// has it (same bits either way).
  ClassifiedMedium(const ClassifiedVolume& v, double unit, double maxColour, bool simd = false, double regularStep = 0.0)
    : Volume(v)
    , Unit(unit)
    , MaxColour(maxColour)
  {
    if (M != OpticalModel::EmissionOnly && regularStep > 0)
    {
      this->StepUnits = SaturatedFloat(regularStep / unit); // FLT_MAX, not inf: 0 x r stays 0
      this->Regular = true;
    }
    const int* dims = v.Dimensions();
    const double points = static_cast<double>(dims[0]) * dims[1] * dims[2];
    // Halved volumes (colours spanning more than FLT_MAX) keep the scalar loop.
    if (this->Regular && simd && CpuHasAvx2() && points < 2147483648.0 && !v.InterpolatesHalved())
    {
      this->View.Values = v.Data();
      for (int a = 0; a < 3; ++a)
      {
        this->View.Dims[a] = dims[a];
      }
      this->View.StrideY = dims[0];
      this->View.StrideZ = dims[0] * dims[1];
      this->View.StepUnits = this->StepUnits;
      this->Simd = true;
    }
  }

  const Grid& Volume;

  /// Whether full steps take the regular-step path (RenderSettings::RegularStepTable).
  bool RegularSteps() const { return this->Regular; }
  /// The volume as the packet path reads it, or null where it does not run (no AVX2, the
  /// SIMD path or the regular-step path off, a halved volume).
  const ClassifiedView* PacketView() const { return this->Simd ? &this->View : nullptr; }

  /// A full lattice step at p on the regular-step path: the interpolated sample, then
  /// ClassifiedStepOptics (what the packet loop computes for it): the step's
  /// transmittance and radiance.
  VO_INLINE void Step(const float p[3], float& transmittance, float weighted[3]) const
  {
    float s[4];
    this->Volume.template Sample<I>(p, s);
    ClassifiedStepOptics(s[3], s, this->StepUnits, transmittance, weighted);
    for (int c = 0; c < 3 && M == OpticalModel::AbsorptionOnly; ++c)
    {
      weighted[c] = 0.f; // no emission (the packet loop does not add it)
    }
  }

  /// The medium at p in physical units: sigma = -ln(1 - alpha) / u (alpha = 1 capped as
  /// in the TF table), glow alpha / u, colour (alpha C) / alpha.
  MediumSample At(const float p[3]) const
  {
    float s[4];
    this->Volume.template Sample<I>(p, s);
    MediumSample m;
    if (!(s[3] > 0.f))
    {
      return m; // transparent or NaN: empty space
    }
    const double alpha = std::min(static_cast<double>(s[3]), 1.0);
    const double depth = alpha >= 1.0 ? TransferFunctionTable::OpaqueOpticalDepth
                                      : std::min(-std::log1p(-alpha), TransferFunctionTable::OpaqueOpticalDepth);
    m.Extinction = SaturatedFloat(depth / this->Unit);
    m.Glow = SaturatedFloat(alpha / this->Unit);
    for (int c = 0; c < 3; ++c)
    {
      m.Color[c] = SaturatedFloat(std::max(s[c], 0.f) / alpha);
    }
    return m;
  }
  VO_INLINE SegmentOptics Piece(const float p[3], double length) const
  {
    return this->Optics(p, length / this->Unit);
  }
  /// Opacity-weighted colours interpolate linearly, but sigma = -ln(1 - alpha) / u does
  /// not: no exact piece integral exists here, so the analytic rule falls back to the
  /// trapezoid rule (documented on Quadrature::Analytic).
  SegmentOptics Analytic(const MediumSample& a, const MediumSample& b, double length) const
  {
    return TrapezoidOptics<M>(a, b, length);
  }
  /// A piece end's medium (looked up once for the two pieces that share it).
  MediumSample AnalyticEnd(const float p[3]) const { return this->At(p); }
  bool MayContribute(float, float maxAlpha) const { return maxAlpha > 0.f; }
  double MaxSourceRadiance() const { return M == OpticalModel::AbsorptionOnly ? 0.0 : this->MaxColour; }

private:
  /// A segment r unit distances long: T = (1 - alpha)^r, and (for emission + absorption)
  /// radiance C (1 - T) = (alpha C) (1 - T) / alpha, which tends to (alpha C) r as alpha -> 0.
  SegmentOptics Optics(const float p[3], double r) const
  {
    float s[4];
    this->Volume.template Sample<I>(p, s);
    SegmentOptics o;
    if (!(s[3] == s[3]))
    {
      return o; // NaN: empty space
    }
    const double alpha = std::min(std::max(static_cast<double>(s[3]), 0.0), 1.0);
    if constexpr (M == OpticalModel::EmissionOnly)
    {
      for (int c = 0; c < 3; ++c)
      {
        o.Radiance[c] = SaturatedFloat(std::max(s[c], 0.f) * r);
      }
    }
    else
    {
      const double x = r * std::log1p(-alpha); // -inf for alpha = 1, and r > 0
      o.Transmittance = std::exp(x);
      o.Opacity = -std::expm1(x);
      if constexpr (M == OpticalModel::EmissionAbsorption)
      {
        const double weight = alpha > 0 ? o.Opacity / alpha : r;
        for (int c = 0; c < 3; ++c)
        {
          o.Radiance[c] = SaturatedFloat(std::max(s[c], 0.f) * weight);
        }
      }
    }
    return o;
  }

  double Unit, MaxColour;
  float StepUnits = 0.f; // a full regular step in unit distances (r)
  bool Regular = false, Simd = false;
  ClassifiedView View;
};

} // namespace detail
} // namespace vo
