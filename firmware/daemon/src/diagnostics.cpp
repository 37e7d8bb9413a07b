#include "facelight/daemon/diagnostics.hpp"

#include <grp.h>
#include <poll.h>
#include <pwd.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <deque>
#include <limits>
#include <nlohmann/json.hpp>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "facelight/core/checked.hpp"
#include "facelight/core/sync.hpp"
#include "facelight/daemon/json_text.hpp"
#include "facelight/drivers/frame_source.hpp"  // monotonicNow

namespace facelight::daemon {
namespace {

std::string errnoText(const std::string& what) { return what + ": " + std::strerror(errno); }

Result<sockaddr_un> addressOf(const std::string& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(a.sun_path))
    return makeError("diagnostics socket '" + path + "': the path must have 1.." +
                     std::to_string(sizeof(a.sun_path) - 1) + " bytes");
  std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
  return a;
}

// Milliseconds from `now` to `deadline` for poll(): 0 once it passed, rounded up (a poll that wakes a fraction of a
// millisecond early would spin), at most INT_MAX (a deadline saturated far away).
int msLeft(Timestamp deadline, Timestamp now) {
  const Duration left = checked::diffSat(deadline, now);
  if (left <= Duration::zero()) return 0;
  const auto ms = std::chrono::ceil<std::chrono::milliseconds>(left).count();
  return ms >= std::numeric_limits<int>::max() ? std::numeric_limits<int>::max() : static_cast<int>(ms);
}

// Writes all of `text` before `deadline`; false on a peer that went away or stopped reading.
bool writeAll(int fd, std::string_view text, Timestamp deadline) {
  while (!text.empty()) {
    const ssize_t n = ::send(fd, text.data(), text.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      text.remove_prefix(static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK)) return false;
    pollfd p{fd, POLLOUT, 0};
    const int r = ::poll(&p, 1, msLeft(deadline, drivers::monotonicNow()));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
  }
  return true;
}

std::string errorJson(const std::string& message) { return dumpJson(nlohmann::json{{"error", message}}); }

std::string tooLong() { return errorJson("request longer than " + std::to_string(kMaxRequest) + " bytes"); }

std::string runHandler(const DiagnosticsServer::Handler& handler, const std::string& request) {
  try {
    return handler(request);
  } catch (const std::exception& e) {  // a handler bug must not take the daemon down with it
    return errorJson(std::string("internal error: ") + e.what());
  } catch (...) {
    return errorJson("internal error");
  }
}

void signal(int eventFd) {
  const std::uint64_t one = 1;
  // A full eventfd counter (it cannot be, at 2^64 − 2) is the only failure; the poll sees it readable either way.
  [[maybe_unused]] const ssize_t n = ::write(eventFd, &one, sizeof one);
}

void drain(int eventFd) {
  std::uint64_t count = 0;
  [[maybe_unused]] const ssize_t n = ::read(eventFd, &count, sizeof count);
}

// The threads for the requests that may wait (snapshot: for frames; record: for the disk), started as they are
// needed, at most `max`. A finished request is put in `finished` and signalled on `doneFd`. The destructor drops the
// queued requests, lets the running ones finish and joins.
class Workers {
 public:
  struct Job {
    std::uint64_t id;
    std::string request;
  };
  struct Finished {
    std::uint64_t id;
    std::string reply;
  };
  Workers(const DiagnosticsServer::Handler& handler, int doneFd, std::size_t max)
      : handler_(handler), doneFd_(doneFd), max_(max) {}
  Workers(const Workers&) = delete;
  Workers& operator=(const Workers&) = delete;
  ~Workers() {
    {
      Lock l(m_);
      stopping_ = true;
      jobs_.clear();
    }
    cv_.notifyAll();
    for (std::thread& t : threads_) t.join();
  }

  /// Queues the request; false if no thread could be started for it (then the caller answers it itself).
  [[nodiscard]] bool submit(std::uint64_t id, std::string request) {
    Lock l(m_);
    if (idle_ == 0 && threads_.size() < max_) {
      try {
        threads_.emplace_back([this] { run(); });
      } catch (const std::system_error&) {
        if (threads_.empty()) return false;  // otherwise it waits for one of the running threads
      }
    }
    jobs_.push_back({id, std::move(request)});
    cv_.notifyOne();
    return true;
  }

  std::vector<Finished> takeFinished() {
    Lock l(m_);
    return std::exchange(finished_, {});
  }

 private:
  void run() {
    Lock l(m_);
    for (;;) {
      ++idle_;
      cv_.wait(l, [this]() FL_REQUIRES(m_) { return stopping_ || !jobs_.empty(); });
      --idle_;
      if (stopping_) return;
      Job job = std::move(jobs_.front());
      jobs_.pop_front();
      l.unlock();
      std::string reply = runHandler(handler_, job.request);
      l.lock();
      finished_.push_back({job.id, std::move(reply)});
      signal(doneFd_);
    }
  }

  const DiagnosticsServer::Handler& handler_;
  const int doneFd_;
  const std::size_t max_;
  std::vector<std::thread> threads_;  ///< touched by the serving thread only (submit, the destructor)
  Mutex m_;
  CondVar cv_;
  std::deque<Job> jobs_ FL_GUARDED_BY(m_);
  std::vector<Finished> finished_ FL_GUARDED_BY(m_);
  std::size_t idle_ FL_GUARDED_BY(m_) = 0;
  bool stopping_ FL_GUARDED_BY(m_) = false;
};

struct Connection {
  enum class State { Reading, Handling, Writing, Closed };
  drivers::UniqueFd fd;
  std::uint64_t id = 0;
  State state = State::Reading;
  Timestamp deadline{};  ///< Reading: for the whole line; Writing: for the whole answer; Handling: none
  std::string in;
  std::string out;
  std::size_t sent = 0;
};

// The serving loop's state and steps, on the diagnostics thread only. Connections are kept in the order they were
// accepted, so the first idle one is the oldest.
class Loop {
 public:
  Loop(const DiagnosticsServer::Handler& handler, const DiagnosticsOptions& options, Workers& workers)
      : handler_(handler), options_(options), workers_(workers) {}

  void acceptAll(int listenFd) {
    for (int batch = 0; batch < 64; ++batch) {  // bounded, so that a flood of connects does not starve the rest
      drivers::UniqueFd fd(::accept4(listenFd, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK));
      if (!fd.valid()) {
        if (errno == EINTR || errno == ECONNABORTED) continue;
        if (errno != EAGAIN && errno != EWOULDBLOCK) {
          // Out of descriptors (EMFILE, ENFILE) or memory: the listening socket stays readable, so stop polling it
          // for a moment rather than spin.
          acceptPausedUntil_ = drivers::monotonicNow() + std::chrono::milliseconds(100);
          note("accept: " + std::string(std::strerror(errno)) + " (accepting again in 100 ms)");
        }
        return;
      }
      prune();
      if (conns_.size() >= options_.maxConnections && !makeRoom()) {
        ++refused_;
        continue;  // every open one has a request in hand: the newcomer is closed unanswered
      }
      Connection c;
      c.fd = std::move(fd);
      c.id = ++lastId_;
      c.deadline = checked::plusSat(drivers::monotonicNow(), options_.requestDeadline);
      conns_.push_back(std::move(c));
      if (options_.checkPeer) {
        ucred cred{};
        socklen_t len = sizeof cred;
        std::optional<std::string> why;
        if (::getsockopt(conns_.back().fd.get(), SOL_SOCKET, SO_PEERCRED, &cred, &len) != 0)
          why = std::string("its credentials cannot be read: ") + std::strerror(errno);
        else
          why = peerRefusal(cred.uid, cred.gid, options_.group);
        if (why) {
          note("diagnostics: refused pid " + std::to_string(cred.pid) + ": " + *why);
          reply(conns_.back(), errorJson("permission denied: " + *why));
          continue;
        }
      }
      read(conns_.back());  // a client usually writes its line right after its connect: spare it a poll round
    }
  }

  void read(Connection& c) {
    char buf[kMaxRequest];
    for (;;) {
      const ssize_t n = ::recv(c.fd.get(), buf, sizeof buf, MSG_DONTWAIT);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
      if (n < 0) {
        c.state = Connection::State::Closed;
        return;
      }
      if (n == 0) return take(c, scanRequest(c.in, true));  // the peer closed its side: what it sent is the request
      const std::size_t before = c.in.size();
      c.in.append(buf, static_cast<std::size_t>(n));
      if (RequestScan s = scanRequest(c.in, false, before); s.kind != RequestScan::Kind::Incomplete)
        return take(c, std::move(s));
    }
  }

  void write(Connection& c) {
    while (c.sent < c.out.size()) {
      const ssize_t n = ::send(c.fd.get(), c.out.data() + c.sent, c.out.size() - c.sent, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n > 0) {
        c.sent += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;  // the rest when poll says it fits
      c.state = Connection::State::Closed;                             // the peer went away
      return;
    }
    ++answered_;
    c.state = Connection::State::Closed;
  }

  void takeFinished() {
    for (Workers::Finished& f : workers_.takeFinished()) {
      const auto it = std::find_if(conns_.begin(), conns_.end(), [&](const Connection& c) { return c.id == f.id; });
      if (it != conns_.end() && it->state == Connection::State::Handling) reply(*it, std::move(f.reply));
    }
  }

  /// Closes the connections past their deadline (silently: a client that says nothing gets nothing).
  void expire(Timestamp now) {
    for (Connection& c : conns_)
      if ((c.state == Connection::State::Reading || c.state == Connection::State::Writing) && c.deadline <= now)
        c.state = Connection::State::Closed;
  }

  void prune() {
    std::erase_if(conns_, [](const Connection& c) { return c.state == Connection::State::Closed; });
  }

  /// Fills `fds` with the connections to watch (from `fds[first]` on) and returns poll()'s timeout: the nearest
  /// deadline, a pending log line's or the accept pause's end; -1 for none.
  int watch(std::vector<pollfd>& fds, std::vector<std::size_t>& which, Timestamp now) {
    which.clear();
    Timestamp next = Timestamp{Duration::max()};
    for (std::size_t i = 0; i < conns_.size(); ++i) {
      const Connection& c = conns_[i];
      if (c.state != Connection::State::Reading && c.state != Connection::State::Writing) continue;
      fds.push_back({c.fd.get(), static_cast<short>(c.state == Connection::State::Reading ? POLLIN : POLLOUT), 0});
      which.push_back(i);
      next = std::min(next, c.deadline);
    }
    if (dropped_ + refused_ > 0) next = std::min(next, checked::plusSat(lastNote_, std::chrono::seconds(1)));
    if (acceptPaused(now)) next = std::min(next, acceptPausedUntil_);
    return next == Timestamp{Duration::max()} ? -1 : msLeft(next, now);
  }

  void onEvent(std::size_t index, short revents) {
    if (revents == 0) return;
    Connection& c = conns_[index];
    if (c.state == Connection::State::Reading)
      read(c);
    else if (c.state == Connection::State::Writing)
      write(c);
  }

  [[nodiscard]] bool acceptPaused(Timestamp now) const { return now < acceptPausedUntil_; }

  /// The dropped and refused connections, in one line at most every second (a flood must not flood the journal).
  void flushNotes(Timestamp now, bool last = false) {
    if (dropped_ + refused_ == 0 || (!last && checked::diffSat(now, lastNote_) < std::chrono::seconds(1))) return;
    std::string line = "diagnostics: over the cap of " + std::to_string(options_.maxConnections) + " connections, ";
    if (dropped_ > 0) line += std::to_string(dropped_) + " dropped (the oldest idle first)";
    if (refused_ > 0)
      line += std::string(dropped_ > 0 ? ", " : "") + std::to_string(refused_) + " new ones refused (all busy)";
    dropped_ = refused_ = 0;
    note(line);
  }

  [[nodiscard]] std::uint64_t answered() const { return answered_; }

 private:
  void take(Connection& c, RequestScan s) {
    c.in.clear();
    if (s.kind == RequestScan::Kind::Line) return request(c, std::move(s.line));
    reply(c, requestErrorJson(s.kind));
  }

  void request(Connection& c, std::string line) {
    if (options_.answersAtOnce(line)) return reply(c, runHandler(handler_, line));
    c.state = Connection::State::Handling;
    if (!workers_.submit(c.id, line)) reply(c, runHandler(handler_, line));
  }

  void reply(Connection& c, std::string text) {
    c.out = std::move(text);
    c.out += '\n';
    c.sent = 0;
    c.state = Connection::State::Writing;
    // The answer gets its own deadline: a request that waits (snapshot: for the next frame) must not spend the
    // client's time to read the request in.
    c.deadline = checked::plusSat(drivers::monotonicNow(), options_.requestDeadline);
    write(c);
  }

  // Over the cap: the oldest connection that has sent nothing, else the oldest still sending its line (a client
  // trickling bytes to look busy), is dropped. False if every open one has its request in hand.
  bool makeRoom() {
    auto victim = std::find_if(conns_.begin(), conns_.end(), [](const Connection& c) {
      return c.state == Connection::State::Reading && c.in.empty();
    });
    if (victim == conns_.end())
      victim = std::find_if(conns_.begin(), conns_.end(),
                            [](const Connection& c) { return c.state == Connection::State::Reading; });
    if (victim == conns_.end()) return false;
    conns_.erase(victim);
    ++dropped_;
    flushNotes(drivers::monotonicNow());
    return true;
  }

  void note(const std::string& line) {
    lastNote_ = drivers::monotonicNow();
    options_.log(line);
  }

  const DiagnosticsServer::Handler& handler_;
  const DiagnosticsOptions& options_;
  Workers& workers_;
  std::vector<Connection> conns_;
  std::uint64_t lastId_ = 0;
  std::uint64_t answered_ = 0;
  std::uint64_t dropped_ = 0, refused_ = 0;  ///< not yet logged
  Timestamp lastNote_{Duration::min()};
  Timestamp acceptPausedUntil_{};
};

}  // namespace

RequestScan scanRequest(std::string_view received, bool peerClosed, std::size_t searchFrom) {
  RequestScan s;
  const auto nl = received.find('\n', std::min(searchFrom, received.size()));
  if (nl == std::string_view::npos && received.size() <= kMaxRequest && !peerClosed) return s;
  const std::string_view line = received.substr(0, nl);  // all of it when the peer closed without a '\n'
  if (line.size() > kMaxRequest) {
    s.kind = RequestScan::Kind::TooLong;
  } else if (nl == std::string_view::npos && line.empty()) {
    s.kind = RequestScan::Kind::Empty;
  } else {
    s.kind = RequestScan::Kind::Line;
    s.line = line.ends_with('\r') ? line.substr(0, line.size() - 1) : line;
  }
  return s;
}

std::string requestErrorJson(RequestScan::Kind kind) {
  return kind == RequestScan::Kind::TooLong ? tooLong() : errorJson("empty request");
}

bool isQuickDiagnosticsRequest(std::string_view request) {
  return request == "ping" || request == "status" || request == "light";
}

std::optional<std::string> peerRefusal(unsigned uid, unsigned gid, const std::string& group) {
  if (uid == 0 || uid == ::geteuid()) return std::nullopt;
  const std::string who = "uid " + std::to_string(uid);
  if (group.empty()) return std::nullopt;
  // The group's id (getgrnam_r: the diagnostics thread is not the only one that may look users up).
  std::vector<char> buf(16384);
  struct group g {};
  struct group* gp = nullptr;
  if (::getgrnam_r(group.c_str(), &g, buf.data(), buf.size(), &gp) != 0 || !gp)
    return who + " is not root or the daemon's user (and there is no group " + group + ")";
  const gid_t want = gp->gr_gid;
  if (gid == want) return std::nullopt;
  passwd pw{};
  passwd* pwp = nullptr;
  std::vector<char> pbuf(16384);
  if (::getpwuid_r(uid, &pw, pbuf.data(), pbuf.size(), &pwp) == 0 && pwp) {
    int n = 64;
    std::vector<gid_t> groups(static_cast<std::size_t>(n));
    if (::getgrouplist(pwp->pw_name, static_cast<gid_t>(gid), groups.data(), &n) < 0) {
      groups.resize(static_cast<std::size_t>(n));
      (void)::getgrouplist(pwp->pw_name, static_cast<gid_t>(gid), groups.data(), &n);
    }
    groups.resize(static_cast<std::size_t>(std::max(0, n)));
    if (std::find(groups.begin(), groups.end(), want) != groups.end()) return std::nullopt;
  }
  return who + " is not root, the daemon's user or a member of group " + group;
}

Result<std::unique_ptr<DiagnosticsServer>> DiagnosticsServer::open(const std::string& path, Handler handler,
                                                                   Duration requestDeadline) {
  DiagnosticsOptions options;
  options.requestDeadline = requestDeadline;
  return open(path, std::move(handler), std::move(options));
}

Result<std::unique_ptr<DiagnosticsServer>> DiagnosticsServer::open(const std::string& path, Handler handler,
                                                                   DiagnosticsOptions options) {
  auto addr = addressOf(path);
  if (!addr) return addr.error();
  if (!handler) return makeError("diagnostics socket '" + path + "': no handler");
  if (options.requestDeadline <= Duration::zero() || options.maxConnections == 0 || options.maxWorkers == 0)
    return makeError("diagnostics socket '" + path + "': the deadline, the connection cap and the workers must be > 0");
  if (!options.answersAtOnce) options.answersAtOnce = isQuickDiagnosticsRequest;
  if (!options.log)
    options.log = [](const std::string& line) { std::fprintf(stderr, "facelightd: %s\n", line.c_str()); };
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode))
      return makeError("diagnostics socket '" + path + "': a file that is not a socket is in the way (not removed)");
    // Only a socket nobody listens on is stale (left by a daemon that did not shut down cleanly). A live one is
    // another daemon's: taking it would cut that daemon's clients off, and unlinking it at our exit would leave the
    // path empty. A non-blocking connect answers at once: 0 or EAGAIN (its backlog is full) is a listener,
    // ECONNREFUSED a stale socket, ENOENT one removed meanwhile; anything else we cannot judge, so it stays.
    drivers::UniqueFd probe(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
    if (!probe.valid()) return makeError(errnoText("diagnostics socket '" + path + "': socket"));
    const bool answered = ::connect(probe.get(), reinterpret_cast<const sockaddr*>(&*addr), sizeof(sockaddr_un)) == 0;
    const int err = errno;
    if (answered || err == EAGAIN || err == EINPROGRESS)
      return makeError("diagnostics socket '" + path + "': another facelightd is listening on " + path +
                       " (not taken; give this one another --socket)");
    if (err == ECONNREFUSED)
      ::unlink(path.c_str());
    else if (err != ENOENT)
      return makeError("diagnostics socket '" + path + "': cannot tell whether anyone listens on it (connect: " +
                       std::strerror(err) + "; not removed)");
  }
  drivers::UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (!fd.valid()) return makeError(errnoText("diagnostics socket '" + path + "': socket"));
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&*addr), sizeof(sockaddr_un)) != 0)
    return makeError(errnoText("diagnostics socket '" + path + "': bind"));
  // What we created, so that the destructor unlinks the path only while it still is this socket.
  struct stat made {};
  if (::lstat(path.c_str(), &made) != 0) return makeError(errnoText("diagnostics socket '" + path + "': stat"));
  if (::chmod(path.c_str(), 0660) != 0) {
    const std::string e = errnoText("diagnostics socket '" + path + "': chmod");
    ::unlink(path.c_str());
    return makeError(e);
  }
  // The loop accepts as fast as connects come and applies its own cap; the backlog only bridges a busy moment.
  if (::listen(fd.get(), 128) != 0) {
    const std::string e = errnoText("diagnostics socket '" + path + "': listen");
    ::unlink(path.c_str());
    return makeError(e);
  }
  drivers::UniqueFd wake(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  drivers::UniqueFd done(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (!wake.valid() || !done.valid()) {
    const std::string e = errnoText("diagnostics socket: eventfd");
    ::unlink(path.c_str());
    return makeError(e);
  }
  return std::unique_ptr<DiagnosticsServer>(new DiagnosticsServer(path, std::move(handler), std::move(options),
                                                                  std::move(fd), std::move(wake), std::move(done),
                                                                  SocketIdentity{made.st_dev, made.st_ino}));
}

DiagnosticsServer::~DiagnosticsServer() {
  // Unlinked only if the path is still our socket: another daemon may have replaced it after ours was removed.
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0 && S_ISSOCK(st.st_mode) && st.st_dev == made_.dev && st.st_ino == made_.ino)
    ::unlink(path_.c_str());
}

void DiagnosticsServer::stop() { signal(wake_.get()); }

std::uint64_t DiagnosticsServer::serve() {
  Workers workers(handler_, done_.get(), options_.maxWorkers);  // declared first: joined after the connections close
  Loop loop(handler_, options_, workers);
  std::vector<pollfd> fds;
  std::vector<std::size_t> which;
  for (;;) {
    Timestamp now = drivers::monotonicNow();
    fds.clear();
    fds.push_back({wake_.get(), POLLIN, 0});
    fds.push_back({done_.get(), POLLIN, 0});
    fds.push_back({loop.acceptPaused(now) ? -1 : listen_.get(), POLLIN, 0});  // a negative fd is not polled
    const int timeout = loop.watch(fds, which, now);
    const int r = ::poll(fds.data(), fds.size(), timeout);
    if (r < 0 && errno != EINTR) break;
    if (r > 0 && (fds[0].revents & POLLIN)) break;
    if (r > 0) {
      for (std::size_t i = 0; i < which.size(); ++i) loop.onEvent(which[i], fds[3 + i].revents);
      if (fds[1].revents & POLLIN) {
        drain(done_.get());
        loop.takeFinished();
      }
    }
    now = drivers::monotonicNow();
    loop.expire(now);
    if (r > 0 && (fds[2].revents & POLLIN)) loop.acceptAll(listen_.get());
    loop.flushNotes(drivers::monotonicNow());
    loop.prune();  // closes what was answered, dropped or expired before the next poll
  }
  loop.flushNotes(drivers::monotonicNow(), true);
  return loop.answered();
}

namespace {

// Connects `fd` (non-blocking) before `deadline`. A listener whose backlog is full answers EAGAIN at once (AF_UNIX
// does not queue the connect): it is there, only busy, so the connect is tried again until the deadline.
Status connectBy(int fd, const sockaddr_un& addr, const std::string& path, Timestamp deadline) {
  for (;;) {
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(sockaddr_un)) == 0 || errno == EISCONN)
      return {};
    const int err = errno;
    if (err == EINTR) continue;
    if (err == ECONNREFUSED || err == ENOENT)
      return makeError("cannot reach facelightd at '" + path + "' (is it running?): " + std::strerror(err));
    const int left = msLeft(deadline, drivers::monotonicNow());
    if (left == 0) return makeError("facelightd at '" + path + "' did not take the connection within the timeout");
    if (err == EAGAIN || err == EWOULDBLOCK) {
      ::poll(nullptr, 0, std::min(left, 10));
      continue;
    }
    if (err != EINPROGRESS && err != EALREADY)
      return makeError("cannot reach facelightd at '" + path + "': connect: " + std::strerror(err));
    pollfd p{fd, POLLOUT, 0};
    const int r = ::poll(&p, 1, left);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return makeError(errnoText("poll"));
    if (r == 0) return makeError("facelightd at '" + path + "' did not take the connection within the timeout");
    int soErr = 0;
    socklen_t len = sizeof soErr;
    if (::getsockopt(fd, SOL_SOCKET, SO_ERROR, &soErr, &len) != 0) return makeError(errnoText("getsockopt"));
    if (soErr != 0) return makeError("cannot reach facelightd at '" + path + "': connect: " + std::strerror(soErr));
    return {};
  }
}

}  // namespace

Result<std::string> diagnosticsRequest(const std::string& path, std::string_view request, Duration timeout) {
  // The whole exchange, connect included, within `timeout` from here.
  const Timestamp deadline = checked::plusSat(drivers::monotonicNow(), timeout);
  auto addr = addressOf(path);
  if (!addr) return addr.error();
  if (request.find('\n') != std::string_view::npos) return makeError("a diagnostics request is one line");
  drivers::UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (!fd.valid()) return makeError(errnoText("socket"));
  if (Status s = connectBy(fd.get(), *addr, path, deadline); !s) return s.error();
  std::string line(request);
  line += '\n';
  if (!writeAll(fd.get(), line, deadline))
    return makeError("facelightd at '" + path + "' did not take the request within the timeout");
  std::string reply;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::recv(fd.get(), buf, sizeof buf, MSG_DONTWAIT);
    if (n > 0) {
      reply.append(buf, static_cast<std::size_t>(n));
      continue;
    }
    if (n == 0) break;
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) return makeError(errnoText("recv"));
    pollfd p{fd.get(), POLLIN, 0};
    const int r = ::poll(&p, 1, msLeft(deadline, drivers::monotonicNow()));
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) return makeError("facelightd at '" + path + "' did not answer within the timeout");
    if (r < 0) return makeError(errnoText("poll"));
  }
  if (reply.empty() || reply.back() != '\n')
    return makeError("facelightd at '" + path + "' closed the connection mid-answer");
  reply.pop_back();
  return reply;
}

}  // namespace facelight::daemon
