#pragma once
// Colour balance between scans (docs/stages.md, "Colour balance"): a rescan's white balance and exposure
// differ from the first scan's, which scales each colour channel (a bright night stand reads 0.09 off its
// own colour of the last scan). The colour tests that tell lookalikes apart and find lost objects again
// compare colours across scans, so the step first measures the scan's per-channel gain against surfaces
// that never move (the model's static structure, whose colours are the first scan's) and divides it out.
#include <cstddef>

#include "engine/core/point_cloud.h"

namespace rescan::points {

struct ColourGainParams {
  float radius = 0.02f;             // metres: a scan point this close to a reference point sees its surface
  std::size_t max_samples = 40000;  // points looked at on each side (every n-th)
  std::size_t min_pairs = 500;      // fewer pairs: no estimate (gain 1)
  int min_channel = 16;             // 0..255: pairs with a channel darker than this on either side are left
                                    //   out of that channel (the ratio of dark values is mostly noise)
  float max_gain = 1.5f;            // each channel's gain is clamped into [1 / max_gain, max_gain]
};

struct ColourGain {
  Vec3f gain = Vec3f::Ones();  // per channel: the scan's colour over the reference's (median of the pairs' ratios)
  std::size_t pairs = 0;       // reference points matched to a scan point
  bool estimated = false;      // enough pairs (and colours on both sides); otherwise gain 1
};

// The per-channel gain of `scan`'s colours over those of `reference` (points in the same frame) on the
// surfaces both see. Deterministic. Either cloud without colours: not estimated. Throws InvalidArgument for
// a radius that is not finite and > 0, max_samples or min_pairs of 0, or max_gain below 1.
ColourGain estimateColourGain(const PointCloud& scan, const PointCloud& reference, const ColourGainParams& params = {});

// The colours divided by the gain (rounded, clamped to 0..255): into the reference's balance.
void removeColourGain(PointCloud& cloud, const ColourGain& gain);

}  // namespace rescan::points
