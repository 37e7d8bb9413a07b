#pragma once
// The mutex, lock and condition variable the threaded layers (drivers/, render/output, firmware/) share, annotated
// for clang's thread-safety analysis (DESIGN.md §4; https://clang.llvm.org/docs/ThreadSafetyAnalysis.html): a member
// declared FL_GUARDED_BY(m) may be read or written only where the analysis can see m held, and a function declared
// FL_REQUIRES(m) only called so. libstdc++'s std::mutex carries no such attributes, hence these thin wrappers; GCC
// ignores the attributes (the macros expand to nothing there), the test `thread_safety` (tests/thread_safety) runs
// `clang++ -Wthread-safety -fsyntax-only` over every source that includes this header and fails on any warning.
// Pure code (pipeline/) never locks: this header lives in core only because it is the one folder all three share.
//
// A condition-variable predicate is a lambda the analysis checks on its own: declare it
// `[&]() FL_REQUIRES(mutex_) { ... }` — it runs with the lock held.
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <utility>

#if defined(__clang__)
#define FL_THREAD_ATTRIBUTE(x) __attribute__((x))
#else
#define FL_THREAD_ATTRIBUTE(x)
#endif
#define FL_CAPABILITY(x) FL_THREAD_ATTRIBUTE(capability(x))
#define FL_SCOPED_CAPABILITY FL_THREAD_ATTRIBUTE(scoped_lockable)
#define FL_GUARDED_BY(x) FL_THREAD_ATTRIBUTE(guarded_by(x))
#define FL_PT_GUARDED_BY(x) FL_THREAD_ATTRIBUTE(pt_guarded_by(x))
#define FL_REQUIRES(...) FL_THREAD_ATTRIBUTE(requires_capability(__VA_ARGS__))
#define FL_ACQUIRE(...) FL_THREAD_ATTRIBUTE(acquire_capability(__VA_ARGS__))
#define FL_RELEASE(...) FL_THREAD_ATTRIBUTE(release_capability(__VA_ARGS__))
#define FL_EXCLUDES(...) FL_THREAD_ATTRIBUTE(locks_excluded(__VA_ARGS__))
#define FL_NO_THREAD_SAFETY_ANALYSIS FL_THREAD_ATTRIBUTE(no_thread_safety_analysis)

namespace facelight {

class CondVar;

/// std::mutex as a capability. Not recursive; lock it through Lock.
class FL_CAPABILITY("mutex") Mutex {
 public:
  Mutex() = default;
  Mutex(const Mutex&) = delete;
  Mutex& operator=(const Mutex&) = delete;
  void lock() FL_ACQUIRE() { m_.lock(); }
  void unlock() FL_RELEASE() { m_.unlock(); }

 private:
  friend class Lock;
  std::mutex m_;
};

/// A scoped lock (std::unique_lock underneath): held from construction to destruction, may be released early with
/// unlock() (and re-taken with lock()); the condition variable waits on it.
class FL_SCOPED_CAPABILITY Lock {
 public:
  explicit Lock(Mutex& m) FL_ACQUIRE(m) : lock_(m.m_) {}
  ~Lock() FL_RELEASE() {}
  Lock(const Lock&) = delete;
  Lock& operator=(const Lock&) = delete;
  void unlock() FL_RELEASE() { lock_.unlock(); }
  void lock() FL_ACQUIRE() { lock_.lock(); }

 private:
  friend class CondVar;
  std::unique_lock<std::mutex> lock_;
};

/// std::condition_variable on a Lock. The waits release the lock while blocked and hold it again on return, as
/// std's do; the analysis cannot follow that hand-over, so they are exempt and the predicate carries FL_REQUIRES.
class CondVar {
 public:
  void notifyOne() noexcept { cv_.notify_one(); }
  void notifyAll() noexcept { cv_.notify_all(); }
  /// Waits, for as long as it takes, until `done()`.
  template <class Pred>
  void wait(Lock& lock, Pred done) FL_NO_THREAD_SAFETY_ANALYSIS {
    cv_.wait(lock.lock_, std::move(done));
  }
  /// Waits for a notification (or a spurious wake-up) or `timeout`.
  template <class Rep, class Period>
  void waitFor(Lock& lock, std::chrono::duration<Rep, Period> timeout) FL_NO_THREAD_SAFETY_ANALYSIS {
    cv_.wait_for(lock.lock_, timeout);
  }
  /// Waits until `done()` or `timeout`; returns done() as last seen (false: timed out first).
  template <class Rep, class Period, class Pred>
  [[nodiscard]] bool waitFor(Lock& lock, std::chrono::duration<Rep, Period> timeout,
                             Pred done) FL_NO_THREAD_SAFETY_ANALYSIS {
    return cv_.wait_for(lock.lock_, timeout, std::move(done));
  }
  /// Waits for a notification (or a spurious wake-up) or the clock to reach `deadline`.
  template <class Clock, class Dur>
  void waitUntil(Lock& lock, std::chrono::time_point<Clock, Dur> deadline) FL_NO_THREAD_SAFETY_ANALYSIS {
    cv_.wait_until(lock.lock_, deadline);
  }
  /// Waits until `done()` or the clock reaches `deadline`; returns done() as last seen.
  template <class Clock, class Dur, class Pred>
  [[nodiscard]] bool waitUntil(Lock& lock, std::chrono::time_point<Clock, Dur> deadline,
                               Pred done) FL_NO_THREAD_SAFETY_ANALYSIS {
    return cv_.wait_until(lock.lock_, deadline, std::move(done));
  }

 private:
  std::condition_variable cv_;
};

}  // namespace facelight
