#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/detail/run_both.h>

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>

using namespace pcl_semantic;

TEST(RunBoth, RunsBothJobsWhateverTheThreadCount)
{
  // Which thread takes which section is OpenMP's choice: only that each job ran once is fixed.
  for (const int threads : {1, 2, 0}) {
    std::atomic<int> first{0}, second{0};
    runBoth(
        threads, [&] { ++first; }, [&] { ++second; });
    EXPECT_EQ(first, 1) << threads << " threads";
    EXPECT_EQ(second, 1) << threads << " threads";
  }
}

TEST(RunBoth, AnExceptionOfEitherJobIsRethrownAfterBothFinished)
{
  for (const int threads : {1, 2}) {
    bool second_ran = false;
    try {
      runBoth(
          threads, [] { throw InputError("first failed"); }, [&] { second_ran = true; });
      ADD_FAILURE() << "no exception with " << threads << " threads";
    }
    catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), "first failed");
    }
    EXPECT_TRUE(second_ran) << threads << " threads";

    bool first_ran = false;
    EXPECT_THROW(runBoth(
                     threads, [&] { first_ran = true; }, [] { throw std::runtime_error("second failed"); }),
                 std::runtime_error);
    EXPECT_TRUE(first_ran) << threads << " threads";

    // Both throw: the first job's exception.
    try {
      runBoth(
          threads, [] { throw InputError("one"); }, [] { throw InputError("two"); });
      ADD_FAILURE() << "no exception";
    }
    catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), "one") << threads << " threads";
    }
  }
}
