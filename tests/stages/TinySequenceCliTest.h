#pragma once
/// @brief A stage CLI test on the shared tiny synthetic sequence (the synth-tiny fixture).

#include "CliTest.h"
#include "SynthFixture.h"

namespace simulcap::test {

class TinySequenceCliTest : public CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    std::string error;
    seq_ = synthFixture(kSynthTiny, &error);
    ASSERT_FALSE(seq_.empty()) << error;
  }
  fs::path seq_;
};

}  // namespace simulcap::test
