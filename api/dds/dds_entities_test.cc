#include "api/dds/dds_entities.h"

#include <unistd.h>

#include <gtest/gtest.h>

namespace drc::api::dds {
namespace {

// A reader has a subscriber and no publisher, a writer the reverse: Cyclone
// answers an error code for the wrong question.
bool IsReader(dds_entity_t entity) { return dds_get_subscriber(entity) > 0 && dds_get_publisher(entity) < 0; }
bool IsWriter(dds_entity_t entity) { return dds_get_publisher(entity) > 0 && dds_get_subscriber(entity) < 0; }

class DdsEntitiesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // Nothing is written: a domain shared with another test binary is harmless.
    StatusOr<dds_entity_t> participant =
        CreateConfiguredParticipant(100 + static_cast<std::uint32_t>(getpid() % 50), "", &domain_);
    ASSERT_TRUE(participant.ok()) << participant.status().ToString();
    participant_ = *participant;
  }
  void TearDown() override {
    if (participant_ > 0) dds_delete(participant_);
    if (domain_ > 0) dds_delete(domain_);
  }
  dds_entity_t domain_ = 0;
  dds_entity_t participant_ = 0;
};

TEST_F(DdsEntitiesTest, TheDaemonReadsStatesAndRequestsAndWritesControlsAndReplies) {
  StatusOr<DrcEndpoints> daemon = CreateEndpoints(participant_, DrcSide::kDaemon);
  ASSERT_TRUE(daemon.ok()) << daemon.status().ToString();
  EXPECT_TRUE(IsReader(daemon->state));
  EXPECT_TRUE(IsWriter(daemon->control));
  EXPECT_TRUE(IsReader(daemon->tighten_request));
  EXPECT_TRUE(IsWriter(daemon->tighten_reply));
}

TEST_F(DdsEntitiesTest, APlantIsTheReverse) {
  StatusOr<DrcEndpoints> plant = CreateEndpoints(participant_, DrcSide::kPlant);
  ASSERT_TRUE(plant.ok()) << plant.status().ToString();
  EXPECT_TRUE(IsWriter(plant->state));
  EXPECT_TRUE(IsReader(plant->control));
  EXPECT_TRUE(IsWriter(plant->tighten_request));
  EXPECT_TRUE(IsReader(plant->tighten_reply));
}

TEST_F(DdsEntitiesTest, ANonParticipantIsAStatusNotACrash) {
  StatusOr<DrcEndpoints> endpoints = CreateEndpoints(-1, DrcSide::kDaemon);
  ASSERT_FALSE(endpoints.ok());
  EXPECT_EQ(endpoints.status().code(), StatusCode::kUnavailable) << endpoints.status().ToString();
}

}  // namespace
}  // namespace drc::api::dds
