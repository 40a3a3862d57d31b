// dlppf collect's protocol run (collect.h) on the in-process simulated rig: the recording it writes, an
// interrupted run resumed at the object it stopped at, and the recording's refusal of another protocol.
#include "src/rig/collect.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

#include "datasets/objects/catalogue.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/rig/sim_session.h"

namespace dlppf {
namespace {

namespace fs = std::filesystem;

class CollectTest : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::TempDir() + "/dlppf_collect_" + std::to_string(getpid()) + "_" +
           testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    rig_ = std::make_unique<SimulatedRig>(SimRigOptions());
    o_.protocol.objects = {3, 5};
    o_.protocol.steps = 2;
    o_.protocol.step_deg = 90;
    o_.protocol.repeats = 1;
    o_.protocol.distances_mm = {200};
    for (int obj : o_.protocol.objects) o_.object_height_mm[obj] = CatalogueLookup(obj).size_mm.z();
    o_.T_base_table = RigLayout().T_base_table;
    o_.T_flange_cam_hand = RigLayout().T_flange_cam_hand;
    r_.robot = &rig_->robot();
    r_.turntable = &rig_->turntable();
    r_.top = &rig_->top_camera();
    r_.hand = &rig_->hand_camera();
    r_.place = [this](int obj) {
      placed_.push_back(obj);
      rig_->SetTurntableScene(obj, 0, 0.0);
    };
  }
  std::string dir_;
  std::unique_ptr<SimulatedRig> rig_;
  CollectOptions o_;
  CollectRig r_;
  std::vector<int> placed_;
};

TEST_F(CollectTest, WritesTheProtocolsRecording) {
  const CollectSummary s = CollectRecording(dir_, o_, r_, false);
  EXPECT_EQ(s.frames, 2u * 2 * 2);  // objects x steps x (top + one distance)
  EXPECT_EQ(placed_, (std::vector<int>{3, 5}));
  const std::shared_ptr<RecordedSession> rec = RecordedSession::Open(dir_);
  ASSERT_TRUE(rec->protocol());
  EXPECT_TRUE(rec->protocol()->complete);
  EXPECT_TRUE(*rec->protocol() == o_.protocol);
  ASSERT_EQ(rec->frames().size(), 8u);
  int hand = 0;
  for (size_t i = 0; i < rec->frames().size(); ++i) {
    const RecordedFrameInfo& f = rec->frames()[i];
    ASSERT_TRUE(f.obj_id && f.step && f.repeat && f.turntable_angle_rad);
    EXPECT_EQ(*f.obj_id, i < 4 ? 3 : 5);
    EXPECT_NEAR(*f.turntable_angle_rad, *f.step * M_PI / 2, 0.02);  // the encoder: offset 0.35 deg, noise
    if (f.camera == "hand") {
      ++hand;
      ASSERT_TRUE(f.T_base_flange && f.distance_mm);
      EXPECT_EQ(*f.distance_mm, 200.0);
      // The camera 200 mm above the object's top, looking down.
      const Pose T_base_cam = *f.T_base_flange * o_.T_flange_cam_hand;
      const double top_z = o_.T_base_table.translation().z() + o_.object_height_mm[*f.obj_id];
      EXPECT_NEAR(T_base_cam.translation().z() - top_z, 200.0, 0.5);
      EXPECT_LT(T_base_cam.linear().col(2).z(), -0.999);
      const RgbdFrame frame = rec->LoadFrame(i);
      EXPECT_EQ(frame.K_depth.width, 320);  // the D435's decimated depth, on its own grid
    } else {
      EXPECT_FALSE(f.T_base_flange);
      EXPECT_EQ(f.camera, "top");
    }
  }
  EXPECT_EQ(hand, 4);
  EXPECT_THROW(CollectRecording(dir_, o_, r_, false), Error);  // a recording is here already
}

TEST_F(CollectTest, AnInterruptedRunResumesAtTheObjectItStoppedAt) {
  auto place = r_.place;
  int calls = 0;
  r_.place = [&](int obj) {
    if (++calls == 2) ThrowError("", "operator", "interrupted");
    place(obj);
  };
  EXPECT_THROW(CollectRecording(dir_, o_, r_, false), Error);
  const std::shared_ptr<RecordedSession> partial = RecordedSession::Open(dir_);
  ASSERT_TRUE(partial->protocol());
  EXPECT_FALSE(partial->protocol()->complete);
  EXPECT_EQ(partial->frames().size(), 4u);  // object 3 only
  // Another protocol cannot continue it.
  CollectOptions other = o_;
  other.protocol.repeats = 2;
  EXPECT_THROW(CollectRecording(dir_, other, r_, true), Error);
  r_.place = place;
  placed_.clear();
  const CollectSummary s = CollectRecording(dir_, o_, r_, true);
  EXPECT_EQ(s.resumed_frames, 4u);
  EXPECT_EQ(s.frames, 8u);
  EXPECT_EQ(placed_, (std::vector<int>{5}));
  const std::shared_ptr<RecordedSession> rec = RecordedSession::Open(dir_);
  EXPECT_TRUE(rec->protocol()->complete);
  for (size_t i = 0; i < rec->frames().size(); ++i) {
    EXPECT_EQ(*rec->frames()[i].obj_id, i < 4 ? 3 : 5);
    EXPECT_TRUE(FileExists((fs::path(dir_) / rec->frames()[i].rgb).string()));
  }
  // The image names continue where the kept frames end.
  EXPECT_EQ(rec->frames()[4].rgb, "top/rgb/000002.png");
  EXPECT_THROW(CollectRecording(dir_, o_, r_, true), Error);  // complete already
}

TEST_F(CollectTest, OptionsAreChecked) {
  CollectOptions bad = o_;
  bad.protocol.distances_mm = {200, 200};
  EXPECT_NE(bad.Check().find("twice"), std::string::npos);
  bad = o_;
  bad.object_height_mm.erase(5);
  EXPECT_NE(bad.Check().find("object 5"), std::string::npos);
  bad = o_;
  bad.protocol.steps = 13;
  bad.protocol.step_deg = 30;
  EXPECT_NE(bad.Check().find("360"), std::string::npos);
  EXPECT_EQ(o_.Check(), "");
}

TEST(ProtocolHandViewTest, FarViewsTiltTowardsTheRobotCloseViewsLookDown) {
  const Eigen::Vector3d axis(600, 0, 120), top(602, 1, 120);
  const Pose close = ProtocolHandView(axis, top, 200, 35, 400);
  EXPECT_LT((close.translation() - (top + Eigen::Vector3d(0, 0, 200))).norm(), 1e-9);
  EXPECT_NEAR(close.linear().col(2).z(), -1.0, 1e-12);
  const Pose far = ProtocolHandView(axis, top, 1000, 35, 400);
  EXPECT_NEAR((far.translation() - axis).norm(), 1000, 1e-9);
  EXPECT_LT(far.translation().x(), axis.x());  // on the robot's side (-x)
  const Eigen::Vector3d z = far.linear().col(2);
  EXPECT_NEAR(std::acos(-z.z()) * 180 / M_PI, 35.0, 1e-9);
}

}  // namespace
}  // namespace dlppf
