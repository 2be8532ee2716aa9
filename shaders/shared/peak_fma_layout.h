// peak_fma.comp <-> bench/peak.h: pure fused multiply-add work, to measure a device's peak arithmetic rate.
#ifndef RESCAN_PEAK_FMA_LAYOUT_H
#define RESCAN_PEAK_FMA_LAYOUT_H
#include "glsl_shim.h"

#define PEAK_BINDING_OUT 0   // float[invocations]
#define PEAK_BINDING_COUNT 1
#define PEAK_WORKGROUP 64
#define PEAK_CHAINS 8        // independent vec4 accumulators per invocation
#define PEAK_FLOPS_PER_ITERATION (PEAK_CHAINS * 4 * 2)  // vec4 FMAs: 4 lanes, 2 flops each

RESCAN_SHARED_BEGIN

struct PeakPush {
  uint iterations;  // loop trips per invocation
  uint count;       // invocations
  float m;          // multiplier (kept below 1 so the values stay finite)
  float c;          // addend
};

RESCAN_SHARED_END

#ifdef __cplusplus
static_assert(sizeof(rescan::shaders::PeakPush) == 16);
#endif
#endif
