// `occloop train` end to end on a small `occloop gen` export with the tiny
// config: pretrain, finetune from it, resume, determinism, and exit 2 with one
// clear line for bad checkpoints, data and configs.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <regex>

#include <nlohmann/json.hpp>

#include "core/io.h"
#include "tests/test_util.h"
#include "tests/train/gen_tree.h"

namespace occloop {
namespace {

struct RunResult {
  int rc = -1;
  std::string out, err;
};

RunResult Occloop(const std::string& args) {
  static int n = 0;
  const std::string base = ::testing::TempDir() + "/occloop_train_cli_" + std::to_string(::getpid()) + "_" + std::to_string(n++);
  const std::string cmd = testing::BinaryDir() + "/apps/occloop " + args + " >" + base + ".out 2>" + base + ".err";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFileToString(base + ".out");
  r.err = ReadFileToString(base + ".err");
  std::filesystem::remove(base + ".out");
  std::filesystem::remove(base + ".err");
  return r;
}

std::string Tiny() { return testing::SourceDir() + "/model/configs/tiny.yaml"; }

// The "epoch N: ..." summary without the timing.
std::string EpochLine(const std::string& out, int epoch) {
  std::smatch m;
  const std::regex re("epoch " + std::to_string(epoch) + ": ([^\n]*), [0-9.]+ samples/s");
  return std::regex_search(out, m, re) ? m[1].str() : "";
}

class TrainCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tree_ = new testing::GenTree(testing::SmokeTree());
    dir_ = new std::string(::testing::TempDir() + "/occloop_train_cli");
    std::filesystem::remove_all(*dir_);
    MakeDirs(*dir_);
  }
  static testing::GenTree* tree_;
  static std::string* dir_;
};
testing::GenTree* TrainCliTest::tree_ = nullptr;
std::string* TrainCliTest::dir_ = nullptr;

TEST_F(TrainCliTest, PretrainFinetuneResumeAndDeterminism) {
  const std::string data = " --data " + tree_->dir + " --scenes 1";
  const std::string pre = *dir_ + "/pre.ckpt", fine = *dir_ + "/fine.ckpt";
  RunResult p = Occloop("train --config " + Tiny() + " --stage pretrain" + data + " --out " + pre + " --epochs 1 --seed 3");
  ASSERT_EQ(p.rc, 0) << p.out << p.err;
  EXPECT_NE(p.out.find("7 samples from 1 scenes"), std::string::npos) << p.out;
  const std::string pre_line = EpochLine(p.out, 1);
  EXPECT_NE(pre_line.find("silog"), std::string::npos) << p.out;
  EXPECT_NE(pre_line.find("sem"), std::string::npos) << p.out;
  EXPECT_EQ(pre_line.find("focal"), std::string::npos) << p.out;  // no 3D labels in pre-training
  EXPECT_TRUE(std::regex_search(p.out, std::regex("epoch 1: [^\n]* samples/s, no validation set\n"))) << p.out;  // no --val: said, not a sentinel
  EXPECT_EQ(p.out.find("-1.0"), std::string::npos) << p.out;
  EXPECT_NE(p.err.find("samples/s ETA"), std::string::npos) << p.err;  // progress line
  ASSERT_TRUE(FileExists(pre));

  // Same seed, same data: the same losses and the same checkpoint bytes (the
  // archive records carry the file's name, so the rerun uses the same name).
  MakeDirs(*dir_ + "/again");
  const std::string pre2 = *dir_ + "/again/pre.ckpt";
  RunResult p2 = Occloop("train --config " + Tiny() + " --stage pretrain" + data + " --out " + pre2 + " --epochs 1 --seed 3");
  ASSERT_EQ(p2.rc, 0) << p2.err;
  EXPECT_EQ(EpochLine(p2.out, 1), pre_line);
  EXPECT_TRUE(ReadFileToString(pre2) == ReadFileToString(pre)) << "checkpoints differ";

  // Fine-tuning from the pre-trained weights, validated on another scene.
  RunResult f = Occloop("train --config " + Tiny() + " --stage finetune" + data + " --init " + pre + " --out " + fine +
                        " --epochs 1 --val " + tree_->dir + " --val-scenes 1");
  ASSERT_EQ(f.rc, 0) << f.out << f.err;
  EXPECT_NE(f.err.find("initialised from " + pre), std::string::npos) << f.err;
  const std::string fine_line = EpochLine(f.out, 1);
  for (const char* term : {"focal", "lovasz", "sem_scal", "geo_scal", "traj"}) {
    EXPECT_NE(fine_line.find(term), std::string::npos) << term << ": " << f.out;
  }
  EXPECT_EQ(fine_line.find("silog"), std::string::npos) << f.out;
  EXPECT_NE(f.out.find("val mIoU"), std::string::npos) << f.out;
  EXPECT_NE(f.out.find("forecast mIoU"), std::string::npos) << f.out;
  ASSERT_TRUE(FileExists(fine));

  // The validation scores are the open-loop tables' (one implementation,
  // metrics/occupancy.h): Table 1's mIoU over mask_camera and Table 2's
  // average forecast mIoU over the full grid, for the same checkpoint on the
  // same scene, to the 4 decimals train prints.
  const nlohmann::json scenes = nlohmann::json::parse(ReadFileToString(tree_->dir + "/" + tree_->version + "/scene.json"));
  const std::string split = *dir_ + "/val_scene.txt";
  WriteFileAtomic(split, scenes.at(0).at("name").get<std::string>() + "\n");
  RunResult o = Occloop("openloop --dataroot " + tree_->dir + " --version " + tree_->version + " --split " + split +
                        " --model preworld:" + fine + " --out " + *dir_ + "/openloop");
  ASSERT_EQ(o.rc, 0) << o.out << o.err;
  const nlohmann::json tables = nlohmann::json::parse(ReadFileToString(*dir_ + "/openloop/tables.json"));
  std::smatch m;
  ASSERT_TRUE(std::regex_search(f.out, m, std::regex("val mIoU ([0-9.]+), forecast mIoU ([0-9.]+)"))) << f.out;
  EXPECT_NEAR(std::stod(m[1].str()), tables.at("table1_occupancy").at("miou_pct").get<double>() / 100.0, 0.5e-4);
  EXPECT_NEAR(std::stod(m[2].str()), tables.at("table2_forecast").at(0).at("miou_avg_pct").get<double>() / 100.0,
              0.5e-4);

  // Resume runs only the missing epoch.
  RunResult r = Occloop("train --config " + Tiny() + " --stage finetune" + data + " --out " + fine + " --epochs 2 --resume");
  ASSERT_EQ(r.rc, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("resuming from " + fine + " after epoch 1"), std::string::npos) << r.err;
  EXPECT_EQ(EpochLine(r.out, 1), "");
  EXPECT_NE(EpochLine(r.out, 2), "") << r.out;
  EXPECT_NE(r.out.find("1 epochs run"), std::string::npos) << r.out;
  // ... and ends where an uninterrupted run of both epochs ends: the same
  // weights and AdamW state, byte for byte.
  const std::string fine2 = *dir_ + "/again/fine.ckpt";
  RunResult u = Occloop("train --config " + Tiny() + " --stage finetune" + data + " --init " + pre + " --out " + fine2 +
                        " --epochs 2");
  ASSERT_EQ(u.rc, 0) << u.out << u.err;
  EXPECT_EQ(EpochLine(u.out, 2), EpochLine(r.out, 2));
  EXPECT_TRUE(ReadFileToString(fine2) == ReadFileToString(fine)) << "resumed and uninterrupted checkpoints differ";

  // Resuming a fine-tuning checkpoint as pre-training is refused.
  RunResult w = Occloop("train --config " + Tiny() + " --stage pretrain" + data + " --out " + fine + " --epochs 3 --resume");
  EXPECT_EQ(w.rc, 2) << w.out << w.err;
  EXPECT_NE(w.err.find("stage"), std::string::npos) << w.err;
}

// --time-limit stops within the epoch with a checkpoint; --resume continues
// at the next sample of the epoch's order and ends where an uninterrupted run
// ends: the same epoch loss and the same checkpoint bytes, wherever it stopped.
TEST_F(TrainCliTest, TimeLimitStopsMidEpochAndResumeEndsWhereAnUninterruptedRunEnds) {
  const std::string data = " --data " + tree_->dir + " --scenes 1";
  // The same file name in two folders: torch's archive names its entries after the file.
  MakeDirs(*dir_ + "/whole");
  MakeDirs(*dir_ + "/cut");
  const std::string whole = *dir_ + "/whole/pre.ckpt", cut = *dir_ + "/cut/pre.ckpt";
  RunResult u = Occloop("train --config " + Tiny() + " --stage pretrain" + data + " --out " + whole + " --epochs 1 --seed 5");
  ASSERT_EQ(u.rc, 0) << u.out << u.err;
  RunResult a = Occloop("train --config " + Tiny() + " --stage pretrain" + data + " --out " + cut +
                        " --epochs 1 --seed 5 --time-limit 0.01");
  ASSERT_EQ(a.rc, 0) << a.out << a.err;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(a.out, m, std::regex("time limit reached in epoch 1 after ([0-9]+) of 7 samples"))) << a.out;
  const std::string stopped_after = m[1].str();
  EXPECT_EQ(EpochLine(a.out, 1), "");  // the epoch did not end
  RunResult b = Occloop("train --config " + Tiny() + " --stage pretrain" + data + " --out " + cut +
                        " --epochs 1 --seed 5 --resume");
  ASSERT_EQ(b.rc, 0) << b.out << b.err;
  EXPECT_NE(b.err.find("in epoch 1 after " + stopped_after + " samples"), std::string::npos) << b.err;
  EXPECT_EQ(EpochLine(b.out, 1), EpochLine(u.out, 1));
  EXPECT_TRUE(ReadFileToString(cut) == ReadFileToString(whole)) << "resumed and uninterrupted checkpoints differ";
}

TEST_F(TrainCliTest, BadInputsExitTwoWithOneLine) {
  const std::string data = " --data " + tree_->dir + " --scenes 1";
  const std::string corrupt = *dir_ + "/corrupt.ckpt";
  WriteFileAtomic(corrupt, "this is not a checkpoint");
  auto one_line = [](const RunResult& r) {
    EXPECT_EQ(r.rc, 2) << r.out << r.err;
    EXPECT_EQ(r.err.find("occloop train: "), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  };
  RunResult c = Occloop("train --config " + Tiny() + " --stage finetune" + data + " --init " + corrupt + " --out " +
                        *dir_ + "/x.ckpt --epochs 1");
  one_line(c);
  EXPECT_NE(c.err.find(corrupt), std::string::npos) << c.err;

  RunResult m = Occloop("train --config " + Tiny() + " --stage pretrain --data " + *dir_ + "/no_such_tree --out " +
                        *dir_ + "/x.ckpt");
  one_line(m);
  EXPECT_NE(m.err.find("no_such_tree"), std::string::npos) << m.err;
  EXPECT_NE(m.err.find("no such folder"), std::string::npos) << m.err;

  const std::string bad_cfg = *dir_ + "/bad.yaml";
  WriteFileAtomic(bad_cfg, ReadFileToString(Tiny()) + "\nbogus_key: 1\n");
  RunResult b = Occloop("train --config " + bad_cfg + " --stage pretrain" + data + " --out " + *dir_ + "/x.ckpt");
  one_line(b);
  EXPECT_NE(b.err.find(bad_cfg), std::string::npos) << b.err;

  const std::string split = *dir_ + "/split.txt";
  WriteFileAtomic(split, "no_such_scene\n");
  RunResult s = Occloop("train --config " + Tiny() + " --stage pretrain --data " + tree_->dir + " --split " + split +
                        " --out " + *dir_ + "/x.ckpt");
  one_line(s);
  EXPECT_NE(s.err.find("no_such_scene"), std::string::npos) << s.err;
  EXPECT_FALSE(FileExists(*dir_ + "/x.ckpt"));
}

}  // namespace
}  // namespace occloop
