#include <gtest/gtest.h>

#include "engine/core/error.h"
#include "engine/core/model.h"

using namespace rescan;

namespace {
TemporalModel twoObjects() {
  TemporalModel m;
  m.objects.push_back({3, 5, {}});
  m.objects.push_back({7, 1, {}});
  m.arrangements.push_back({0, "s_0.ply", {{3, Pose::floor(1, 1, 0), 1.0}, {7, Pose::identity(), 1.0}}});
  return m;
}
}  // namespace

TEST(TemporalModel, FindAndNextUid) {
  const TemporalModel m = twoObjects();
  EXPECT_NO_THROW(m.validate());
  ASSERT_NE(m.find(7), nullptr);
  EXPECT_EQ(m.find(7)->class_id, 1);
  EXPECT_EQ(m.find(4), nullptr);
  EXPECT_EQ(m.nextUid(), 8);
  EXPECT_TRUE(m.isStatic(*m.find(7)));    // wall
  EXPECT_FALSE(m.isStatic(*m.find(3)));   // chair
  EXPECT_NE(m.arrangements[0].find(3), nullptr);
}

TEST(TemporalModel, ValidateRejectsBrokenModels) {
  TemporalModel dup = twoObjects();
  dup.objects[1].uid = 3;
  EXPECT_THROW(dup.validate(), InvalidArgument);
  TemporalModel unknown = twoObjects();
  unknown.arrangements[0].placements.push_back({9, Pose::identity(), 1});
  EXPECT_THROW(unknown.validate(), InvalidArgument);
  TemporalModel twice = twoObjects();
  twice.arrangements[0].placements.push_back({3, Pose::identity(), 1});
  EXPECT_THROW(twice.validate(), InvalidArgument);
  TemporalModel order = twoObjects();
  order.arrangements.push_back({0, "again", {}});
  EXPECT_THROW(order.validate(), InvalidArgument);
  TemporalModel negative_class = twoObjects();  // loadModel refuses it; so must validate (initModel uses it)
  negative_class.objects[0].class_id = -1;
  EXPECT_THROW(negative_class.validate(), InvalidArgument);
  // nextUid() adds one to the largest uid: uids near the int32 limit would overflow it.
  TemporalModel huge = twoObjects();
  huge.objects[1].uid = 2147483647;
  huge.arrangements[0].placements.back().uid = 2147483647;
  EXPECT_THROW(huge.validate(), InvalidArgument);
}

TEST(TemporalModel, NextUidSkipsTheFileNoInstanceValue) {
  TemporalModel m;
  EXPECT_EQ(m.nextUid(), 0);
  m.objects.push_back({1023, 5, {}});
  EXPECT_EQ(m.nextUid(), 1025);
}
