// gpu_selftest.comp <-> tests/gpu: out[i] = in[i] * scale + offset for i < count.
#ifndef RESCAN_GPU_SELFTEST_LAYOUT_H
#define RESCAN_GPU_SELFTEST_LAYOUT_H
#include "glsl_shim.h"

#define SELFTEST_BINDING_IN 0   // float[]
#define SELFTEST_BINDING_OUT 1  // float[]
#define SELFTEST_BINDING_COUNT 2
#define SELFTEST_WORKGROUP 64

RESCAN_SHARED_BEGIN

struct SelftestPush {
  float scale;
  float offset;
  uint count;
  uint pad;
};

RESCAN_SHARED_END

#ifdef __cplusplus
static_assert(sizeof(rescan::shaders::SelftestPush) == 16);
#endif
#endif
