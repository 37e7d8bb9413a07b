// The thread-safety check's own oracle (tests/thread_safety/check.cmake with VIOLATION): every function below breaks
// the locking discipline once, and clang must say "requires holding mutex" for each (each marked "// race N:").
// Never linked; compiled only by the check.
#include "facelight/core/sync.hpp"

namespace {

class Counter {
 public:
  void bumpUnlocked() { ++n_; }  // race 1: written without the lock
  int readAfterUnlock() {
    facelight::Lock lock(mutex_);
    lock.unlock();
    return n_;  // race 2: read after the scoped lock was released early
  }
  bool waitWithBarePredicate() {
    facelight::Lock lock(mutex_);
    return cv_.waitFor(lock, std::chrono::milliseconds(1), [&] { return n_ > 0; });  // race 3: predicate not annotated
  }
  void callsLockedHelper() { helper(); }  // race 4: a FL_REQUIRES function called without the lock
  // Correct uses, which must not be reported:
  void bumpLocked() {
    facelight::Lock lock(mutex_);
    ++n_;
    helper();
  }
  bool waitWithAnnotatedPredicate() {
    facelight::Lock lock(mutex_);
    return cv_.waitFor(lock, std::chrono::milliseconds(1), [&]() FL_REQUIRES(mutex_) { return n_ > 0; });
  }

 private:
  void helper() FL_REQUIRES(mutex_) { n_ = 0; }
  facelight::Mutex mutex_;
  facelight::CondVar cv_;
  int n_ FL_GUARDED_BY(mutex_) = 0;
};

}  // namespace

int main() {
  Counter c;
  c.bumpUnlocked();
  c.bumpLocked();
  (void)c.readAfterUnlock();
  (void)c.waitWithBarePredicate();
  (void)c.waitWithAnnotatedPredicate();
  c.callsLockedHelper();
}
