// The GPU layer on whatever Vulkan device exists (lavapipe here): context creation, device choice,
// buffers in both memories, a compute dispatch checked element by element, and clear errors.
#include <gtest/gtest.h>

#include <cstdlib>
#include <numeric>
#include <utility>
#include <vector>

#include "engine/core/error.h"
#include "engine/gpu/buffer.h"
#include "engine/gpu/compute_pipeline.h"
#include "engine/gpu/context.h"
#include "engine/gpu/kernel_launch.h"
#include "shaders/gpu_selftest.comp.spv.h"
#include "shaders/shared/gpu_selftest_layout.h"
#include "tests/support/gpu_context.h"

namespace rescan::gpu {
namespace {

#define REQUIRE_DEVICE()                                                                   \
  RESCAN_SKIP_UNLESS_VULKAN(fixtures::sharedContext(), "no Vulkan device on this machine"); \
  Context& ctx = *fixtures::sharedContext()

TEST(GpuContext, ParsesDeviceKinds) {
  EXPECT_EQ(parseDeviceKind("auto"), DeviceKind::kAuto);
  EXPECT_EQ(parseDeviceKind("cpu"), DeviceKind::kCpu);
  EXPECT_EQ(parseDeviceKind("vulkan"), DeviceKind::kVulkan);
  EXPECT_THROW(parseDeviceKind("cuda"), InvalidArgument);
  EXPECT_EQ(openContext(DeviceKind::kCpu), nullptr);
}

TEST(GpuContext, UnknownDeviceNameIsAClearError) {
  // Without any device the error says so instead of naming the device asked for.
  RESCAN_SKIP_UNLESS_VULKAN(fixtures::sharedContext(), "no Vulkan device on this machine");
  try {
    Context c(ContextParams{.device = "no-such-device-xyz"});
    FAIL() << "expected GpuError";
  } catch (const GpuError& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-device-xyz"), std::string::npos) << e.what();
  }
  // kAuto turns the same failure into a fallback, never an exception.
  EXPECT_EQ(openContext(DeviceKind::kAuto, ContextParams{.device = "no-such-device-xyz"}), nullptr);
}

TEST(GpuContext, HasNameQueueAndGraphics) {
  REQUIRE_DEVICE();
  EXPECT_FALSE(ctx.deviceName().empty());
  EXPECT_NE(ctx.device(), VK_NULL_HANDLE);
  EXPECT_NE(ctx.queue(), VK_NULL_HANDLE);
  EXPECT_TRUE(ctx.supportsGraphics());  // lavapipe and every desktop GPU have a graphics+compute family
}

TEST(GpuBuffer, RoundTripsBothMemories) {
  REQUIRE_DEVICE();
  std::vector<std::uint32_t> data(1000);
  std::iota(data.begin(), data.end(), 7u);
  for (Memory m : {Memory::kHostVisible, Memory::kDeviceLocal}) {
    Buffer b = Buffer::fromSpan<std::uint32_t>(ctx, data, m);
    EXPECT_EQ(b.size(), data.size() * 4);
    EXPECT_EQ(b.download<std::uint32_t>(data.size()), data);
    EXPECT_EQ(b.download<std::uint32_t>(3, 10), (std::vector<std::uint32_t>{17, 18, 19}));
    b.fill(0xdeadbeefu);
    EXPECT_EQ(b.download<std::uint32_t>(1, 999)[0], 0xdeadbeefu);
    Buffer moved = std::move(b);
    EXPECT_FALSE(b.valid());  // NOLINT(bugprone-use-after-move): moved-from state is specified
    EXPECT_TRUE(moved.valid());
  }
}

TEST(GpuBuffer, OutOfRangeIsRejected) {
  REQUIRE_DEVICE();
  Buffer b(ctx, 16);
  std::uint32_t x[8] = {};
  EXPECT_THROW(b.upload(x, 32), InvalidArgument);
  EXPECT_THROW(b.download(x, 4, 16), InvalidArgument);
  EXPECT_THROW(Buffer(ctx, 0), InvalidArgument);
}

TEST(GpuBuffer, TexelViewIsMadeOnceAndChecked) {
  REQUIRE_DEVICE();
  Buffer b(ctx, 64);
  EXPECT_EQ(b.texelView(), VK_NULL_HANDLE);
  b.makeTexelView(VK_FORMAT_R32_SINT);
  EXPECT_NE(b.texelView(), VK_NULL_HANDLE);
  EXPECT_EQ(b.texelFormat(), VK_FORMAT_R32_SINT);
  EXPECT_THROW(b.makeTexelView(VK_FORMAT_R32G32B32A32_SFLOAT), InvalidArgument);  // descriptor sets cache by id
  Buffer small(ctx, 8);
  EXPECT_THROW(small.makeTexelView(VK_FORMAT_R32G32B32A32_SFLOAT), GpuError);  // not one texel
  EXPECT_THROW(small.makeTexelView(VK_FORMAT_R8_UNORM), InvalidArgument);
  Buffer moved = std::move(b);
  EXPECT_EQ(moved.texelFormat(), VK_FORMAT_R32_SINT);
  const VkFormat one_format[] = {VK_FORMAT_R32_SINT};
  EXPECT_THROW(ComputePipeline(ctx, kGpuSelftestCompSpv, SELFTEST_BINDING_COUNT, 16, "gpu_selftest", one_format),
               InvalidArgument);  // one format per binding
}

using Push = shaders::SelftestPush;

TEST(GpuComputePipeline, DispatchComputesEveryElement) {
  REQUIRE_DEVICE();
  ComputePipeline p(ctx, kGpuSelftestCompSpv, SELFTEST_BINDING_COUNT, sizeof(Push), "gpu_selftest");
  const std::uint32_t n = 1000;  // not a multiple of the workgroup size
  std::vector<float> in(n);
  for (std::uint32_t i = 0; i < n; ++i) in[i] = static_cast<float>(i) * 0.5f;
  Buffer a = Buffer::fromSpan<float>(ctx, in);
  Buffer out(ctx, n * 4 + 4);
  out.fill(0);
  const Push push{2.f, 1.f, n, 0};
  const Buffer* bufs[] = {&a, &out};
  p.run(bufs, &push, groupsFor(n, SELFTEST_WORKGROUP));
  const auto got = out.download<float>(n + 1);
  for (std::uint32_t i = 0; i < n; ++i) ASSERT_EQ(got[i], in[i] * 2.f + 1.f) << i;
  EXPECT_EQ(got[n], 0.f);  // nothing written past count
  // Reuse with the same buffers (cached descriptor set) and a second dispatch in one submission.
  const Push push2{1.f, -1.f, n, 0};
  ctx.submit([&](VkCommandBuffer cmd) {
    p.record(cmd, bufs, &push2, groupsFor(n, SELFTEST_WORKGROUP));
    computeBarrier(cmd);
  });
  EXPECT_EQ(out.download<float>(1, 10)[0], in[10] - 1.f);
}

TEST(GpuComputePipeline, FreshBuffersNeverMeetStaleDescriptorSets) {
  // Buffers destroyed and recreated with other sizes (drivers recycle VkBuffer handles), more buffer
  // combinations than the descriptor-set cache holds: every dispatch must see its own buffers.
  REQUIRE_DEVICE();
  ComputePipeline p(ctx, kGpuSelftestCompSpv, SELFTEST_BINDING_COUNT, sizeof(Push), "gpu_selftest");
  for (std::uint32_t round = 0; round < 150; ++round) {
    const std::uint32_t n = 16 + (round * 37) % 500;
    std::vector<float> in(n, static_cast<float>(round));
    Buffer a = Buffer::fromSpan<float>(ctx, in);
    Buffer out(ctx, n * 4);
    const Push push{1.f, 0.5f, n, 0};
    const Buffer* bufs[] = {&a, &out};
    p.run(bufs, &push, groupsFor(n, SELFTEST_WORKGROUP));
    const auto got = out.download<float>(n);
    ASSERT_EQ(got.front(), static_cast<float>(round) + 0.5f) << round;
    ASSERT_EQ(got.back(), static_cast<float>(round) + 0.5f) << round;
  }
}

TEST(GpuComputePipeline, WrongBindingsAndDispatchAreRejected) {
  REQUIRE_DEVICE();
  ComputePipeline p(ctx, kGpuSelftestCompSpv, SELFTEST_BINDING_COUNT, sizeof(Push), "gpu_selftest");
  Buffer a(ctx, 64);
  const Push push{1, 0, 1, 0};
  const Buffer* one[] = {&a};
  EXPECT_THROW(p.run(one, &push, 1), InvalidArgument);
  const Buffer* two[] = {&a, &a};
  EXPECT_THROW(p.run(two, &push, 0), InvalidArgument);
  const std::uint32_t bad_spirv[] = {0x12345678u, 0u, 0u, 0u, 0u};
  EXPECT_THROW(ComputePipeline(ctx, bad_spirv, 1, 0, "garbage"), InvalidArgument);
}

const KernelSpec kSelftest{kGpuSelftestCompSpv, SELFTEST_BINDING_COUNT, sizeof(Push), "gpu_selftest"};

TEST(GpuKernelLauncher, GrowsScratchAndReadsBackEveryLaunch) {
  // Sizes that grow past the first 4 KiB scratch buffer and shrink again: every launch sees its own data.
  REQUIRE_DEVICE();
  KernelLauncher launcher;
  for (const std::uint32_t n : {10u, 1000u, 5000u, 37u, 20000u}) {
    std::vector<float> in(n), out(n, -1.f);
    for (std::uint32_t i = 0; i < n; ++i) in[i] = static_cast<float>(i + n);
    const Push push{2.f, 0.5f, n, 0};
    const KernelBinding b[] = {KernelBinding::out<float>(SELFTEST_BINDING_OUT, out),
                               KernelBinding::in<float>(SELFTEST_BINDING_IN, in)};
    launcher.launch(ctx, kSelftest, b, &push, groupsFor(n, SELFTEST_WORKGROUP));
    for (std::uint32_t i = 0; i < n; ++i) ASSERT_EQ(out[i], in[i] * 2.f + 0.5f) << n << " " << i;
  }
}

TEST(GpuKernelLauncher, ResidentBuffersAndWrongBindingsAreChecked) {
  REQUIRE_DEVICE();
  KernelLauncher launcher;
  const std::vector<float> in = {1.f, 2.f, 3.f};
  const Buffer resident = Buffer::fromSpan<float>(ctx, in);
  std::vector<float> out(3);
  const Push push{1.f, 1.f, 3, 0};
  const KernelBinding ok[] = {KernelBinding::bound(SELFTEST_BINDING_IN, resident),
                              KernelBinding::out<float>(SELFTEST_BINDING_OUT, out)};
  launcher.launch(ctx, kSelftest, ok, &push, 1);
  EXPECT_EQ(out, (std::vector<float>{2.f, 3.f, 4.f}));
  const KernelBinding twice[] = {KernelBinding::bound(SELFTEST_BINDING_IN, resident),
                                 KernelBinding::bound(SELFTEST_BINDING_IN, resident)};
  EXPECT_THROW(launcher.launch(ctx, kSelftest, twice, &push, 1), InvalidArgument);
  EXPECT_THROW(launcher.launch(ctx, kSelftest, std::span(ok).first(1), &push, 1), InvalidArgument);
  const KernelSpec other{kGpuSelftestCompSpv, SELFTEST_BINDING_COUNT, sizeof(Push), "another_kernel"};
  EXPECT_THROW(launcher.launch(ctx, other, ok, &push, 1), InvalidArgument);
}

}  // namespace
}  // namespace rescan::gpu
