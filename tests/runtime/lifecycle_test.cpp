// tests/runtime/lifecycle_test.cpp — the real-time set-up of the daemon's threads: a helper
// thread started from the pinned SCHED_FIFO reactor leaves both its priority and its CPU.
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <thread>

#include "horizon/runtime/lifecycle.hpp"

namespace {

using horizon::runtime::leave_realtime;

struct ThreadState {
  int policy = -1;
  int priority = -1;
  cpu_set_t cpus{};
};

ThreadState state_of_this_thread() {
  ThreadState s;
  sched_param sp{};
  pthread_getschedparam(pthread_self(), &s.policy, &sp);
  s.priority = sp.sched_priority;
  pthread_getaffinity_np(pthread_self(), sizeof s.cpus, &s.cpus);
  return s;
}

TEST(LeaveRealtime, a_helper_of_a_pinned_fifo_thread_leaves_its_priority_and_its_cpu) {
  ThreadState inherited, left;
  bool fifo = false;
  std::thread reactor([&] {
    cpu_set_t zero;
    CPU_ZERO(&zero);
    CPU_SET(0, &zero);
    ASSERT_EQ(pthread_setaffinity_np(pthread_self(), sizeof zero, &zero), 0);
    sched_param sp{};
    sp.sched_priority = 10;
    fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;  // needs CAP_SYS_NICE
    std::thread helper([&] {
      inherited = state_of_this_thread();
      leave_realtime(0);
      left = state_of_this_thread();
    });
    helper.join();
  });
  reactor.join();
  // What a thread inherits from the reactor: its CPU, and its FIFO priority where it was granted.
  EXPECT_EQ(CPU_COUNT(&inherited.cpus), 1);
  EXPECT_TRUE(CPU_ISSET(0, &inherited.cpus));
  if (fifo) {
    EXPECT_EQ(inherited.policy, SCHED_FIFO);
  }
  EXPECT_EQ(left.policy, SCHED_OTHER);
  EXPECT_EQ(left.priority, 0);
  if (::sysconf(_SC_NPROCESSORS_ONLN) > 1) {
    EXPECT_FALSE(CPU_ISSET(0, &left.cpus));
    EXPECT_GE(CPU_COUNT(&left.cpus), 1);
  }
}

TEST(LeaveRealtime, without_a_reactor_cpu_only_the_policy_changes) {
  ThreadState before, after;
  std::thread t([&] {
    before = state_of_this_thread();
    EXPECT_TRUE(leave_realtime(-1));
    after = state_of_this_thread();
  });
  t.join();
  EXPECT_EQ(after.policy, SCHED_OTHER);
  EXPECT_TRUE(CPU_EQUAL(&before.cpus, &after.cpus));
}

}  // namespace
