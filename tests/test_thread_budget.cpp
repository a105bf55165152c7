#include <pcl_semantic/common/detail/thread_budget.h>

#include <gtest/gtest.h>

#include <omp.h>

#include <chrono>
#include <csignal>
#include <thread>
#include <sys/wait.h>
#include <unistd.h>

using namespace pcl_semantic;

TEST(ThreadBudget, TheRuleLeavesTheBusyCoresAndAtLeastOneThread)
{
  EXPECT_EQ(threadsLeftBy(0.0, 2), 2);
  EXPECT_EQ(threadsLeftBy(0.4, 2), 2); // a little background work takes no core
  EXPECT_EQ(threadsLeftBy(0.97, 2), 1); // one process spinning
  EXPECT_EQ(threadsLeftBy(1.6, 4), 2);
  EXPECT_EQ(threadsLeftBy(7.0, 2), 1);
  EXPECT_EQ(threadsLeftBy(-0.2, 2), 2); // tick round-off
}

TEST(ThreadBudget, AnExplicitThreadCountIsKept)
{
  EXPECT_EQ(threadsToUse(1), 1);
  EXPECT_EQ(threadsToUse(3), 3);
  EXPECT_GE(threadsToUse(0), 1);
  EXPECT_LE(threadsToUse(0), omp_get_max_threads());
}

TEST(ThreadBudget, AnotherProcessSpinningOnACoreTakesItFromTheDefault)
{
  if (omp_get_max_threads() < 2 || std::thread::hardware_concurrency() < 2)
    GTEST_SKIP() << "one core: nothing to leave";
  const pid_t spinner = fork();
  ASSERT_GE(spinner, 0);
  if (spinner == 0) {
    volatile unsigned long n = 0;
    for (;;)
      n = n + 1; // another process keeping one core busy (not pinned)
  }
  threadsToUse(0); // opens a window
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const int with_spinner = threadsToUse(0);
  kill(spinner, SIGKILL);
  waitpid(spinner, nullptr, 0);
  // At most all but one: the machine may be busier still, never less busy.
  EXPECT_LE(with_spinner, omp_get_max_threads() - 1);
  EXPECT_GE(with_spinner, 1);
}
