#pragma once
/// @brief A GoogleTest suite base holding the default body and the shipped pose prior,
/// made once per suite (the body takes ~0.8 s).

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>

#include "body/BodyModel.h"
#include "body/DefaultBody.h"
#include "body/PosePrior.h"

namespace simulcap::test {

class BodyAndPriorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = std::make_unique<BodyModel>(makeDefaultBody());
    prior_ = std::make_unique<PosePrior>(PosePrior::read(
        std::filesystem::path(SIMULCAP_SOURCE_DIR) / "datasets/body/pose_prior.json"));
  }
  static void TearDownTestSuite() {
    model_.reset();
    prior_.reset();
  }
  static const BodyModel& model() { return *model_; }
  static const PosePrior& prior() { return *prior_; }

 private:
  inline static std::unique_ptr<BodyModel> model_;
  inline static std::unique_ptr<PosePrior> prior_;
};

}  // namespace simulcap::test
