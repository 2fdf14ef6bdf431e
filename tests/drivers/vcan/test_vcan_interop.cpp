// GIVEN can-utils on the same vcan buses WHEN the driver and the emulated joints talk THEN
// candump shows every frame, and each frame it logged decodes with a valid CRC under our codec;
// frames injected with cansend (bad CRC, replayed counter, unknown id, classic frame, foreign
// id, error frames, a bad command) are rejected and counted, and change nothing else.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "scenarios.hpp"
#include "vcan_support.hpp"

namespace wbc::test {
namespace {

struct LoggedFrame {
  std::string iface;
  drivers::CanFrame frame;
};

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// One line of `candump -L`: "(1712.000001) wbcvcan0 102##1AABB..." (FD) or "123#AABB" (classic).
bool parseLogLine(const std::string& line, LoggedFrame& out) {
  const std::size_t p1 = line.find(") ");
  if (p1 == std::string::npos) return false;
  const std::size_t p2 = line.find(' ', p1 + 2);
  if (p2 == std::string::npos) return false;
  out.iface = line.substr(p1 + 2, p2 - p1 - 2);
  const std::string f = line.substr(p2 + 1);
  const std::size_t hash = f.find('#');
  if (hash == std::string::npos) return false;
  out.frame = drivers::CanFrame{};
  out.frame.id = static_cast<std::uint32_t>(std::strtoul(f.substr(0, hash).c_str(), nullptr, 16));
  std::size_t d = hash + 1;
  if (d < f.size() && f[d] == '#') {
    out.frame.flags = drivers::CanFrame::kFd;
    if ((hexValue(f[d + 1]) & 1) != 0) out.frame.flags |= drivers::CanFrame::kBrs;
    d += 2;
  }
  int n = 0;
  for (; d + 1 < f.size() && n < 64; d += 2) {
    const int hi = hexValue(f[d]);
    const int lo = hexValue(f[d + 1]);
    if (hi < 0 || lo < 0) break;
    out.frame.data[n++] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  out.frame.len = static_cast<std::uint8_t>(n);
  return true;
}

std::string hex(const std::uint8_t* d, int n) {
  static const char* digits = "0123456789ABCDEF";
  std::string s;
  for (int i = 0; i < n; ++i) {
    s += digits[d[i] >> 4];
    s += digits[d[i] & 15];
  }
  return s;
}

// cansend IFACE FRAME as a child process with an argument vector (no shell); its exit status,
// or -1 when it could not run or did not exit normally.
int cansend(const char* iface, const std::string& frame) {
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    execlp("cansend", "cansend", iface, frame.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::vector<std::string> readLines(const std::string& path) {
  std::vector<std::string> lines;
  std::ifstream in(path);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

}  // namespace

TEST_CASE("GIVEN candump on the four buses WHEN 50 lockstep cycles run THEN it logs every command and state frame and each decodes with a valid CRC") {
  Run<VcanRig> run;
  const VcanEnv& env = vcanEnv();
  char path[] = "/tmp/wbc-candump-XXXXXX";
  const int fd = mkstemp(path);
  REQUIRE(fd >= 0);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    dup2(fd, STDOUT_FILENO);
    execlp("candump", "candump", "-L", env.names[0], env.names[1], env.names[2], env.names[3], static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fd);
  // candump is ready once it logs a probe frame on every bus (0x7F0: no one else listens to it).
  drivers::CanFrame probe;
  probe.id = 0x7F0;
  probe.len = 1;
  bool ready = false;
  for (int attempt = 0; attempt < 200 && !ready; ++attempt) {
    for (int b = 0; b < 4; ++b) run.rig().injector(b).send(probe);
    usleep(50'000);
    int seen[4] = {};
    for (const std::string& l : readLines(path)) {
      LoggedFrame f;
      if (!parseLogLine(l, f) || f.frame.id != 0x7F0) continue;
      for (int b = 0; b < 4; ++b) seen[b] += f.iface == env.names[b] ? 1 : 0;
    }
    ready = seen[0] > 0 && seen[1] > 0 && seen[2] > 0 && seen[3] > 0;
  }
  REQUIRE(ready);
  const std::uint64_t first = run.cycle();
  run.steps(50);
  usleep(200'000);
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  CHECK(run.errorFree());

  int commands[4] = {}, states[4] = {}, bad = 0;
  std::uint8_t last_counter[4] = {};
  int counter_breaks = 0;
  for (const std::string& l : readLines(path)) {
    LoggedFrame f;
    if (!parseLogLine(l, f) || f.frame.id == 0x7F0) continue;
    int b = -1;
    for (int k = 0; k < 4; ++k)
      if (f.iface == env.names[k]) b = k;
    REQUIRE(b >= 0);
    if (f.frame.id == drivers::proto::commandId(b)) {
      drivers::proto::CommandFrameData d;
      if (drivers::proto::decodeCommand(f.frame, b, d) != drivers::proto::DecodeStatus::kOk) {
        ++bad;
        continue;
      }
      if (commands[b] > 0 && d.counter != static_cast<std::uint8_t>(last_counter[b] + 1)) ++counter_breaks;
      last_counter[b] = d.counter;
      ++commands[b];
      continue;
    }
    int sb = 0, node = 0;
    if (!drivers::proto::parseStateId(f.frame.id, sb, node) || sb != b) {
      ++bad;
      continue;
    }
    drivers::proto::StateFrameData s;
    if (drivers::proto::decodeState(f.frame, b, node, s) != drivers::proto::DecodeStatus::kOk) ++bad;
    else ++states[b];
  }
  std::remove(path);
  CHECK(bad == 0);
  CHECK(counter_breaks == 0);
  for (int b = 0; b < 4; ++b) {
    CAPTURE(b);
    CHECK(commands[b] == 50);
    CHECK(states[b] == 50 * kBusJoints[b]);
  }
  (void)first;
}

TEST_CASE("GIVEN cansend WHEN it injects bad frames THEN the driver and the joints reject and count each one, nothing else changes") {
  Run<VcanRig> run;
  run.warmup();
  const VcanEnv& env = vcanEnv();
  const int joint = 1;  // bus 0, node 2
  drivers::EmulatedJointNode& node = run.rig().emulatorBus(0).node(2);
  auto validState = [&](std::uint8_t counter, std::uint8_t echo) {
    drivers::proto::StateFrameData s;
    s.counter = counter;
    s.echo = echo;
    s.mode = JointMode::kTorque;
    drivers::CanFrame f;
    REQUIRE(drivers::proto::encodeState(s, 0, 2, f) == drivers::proto::EncodeStatus::kOk);
    return f;
  };
  const JointCounters before = run.jc(joint);

  SUBCASE("a state frame with a bad CRC") {
    drivers::CanFrame f = validState(node.nextAliveCounter(), run.engine().lastCommandCounter(0));
    f.data[14] ^= 0xFF;
    REQUIRE(cansend(env.names[0], "202##1" + hex(f.data, 16)) == 0);
    run.rig().expectForeignFrameAtController(0);
    run.step();
    CHECK(run.jc(joint).crc_errors == before.crc_errors + 1);
  }
  SUBCASE("a replayed state frame (stale alive counter, valid CRC)") {
    const std::uint8_t seen = static_cast<std::uint8_t>(node.nextAliveCounter() - 1);
    drivers::CanFrame f = validState(seen, run.engine().lastCommandCounter(0));
    REQUIRE(cansend(env.names[0], "202##1" + hex(f.data, 16)) == 0);
    run.rig().expectForeignFrameAtController(0);
    run.step();
    CHECK(run.jc(joint).repeated == before.repeated + 1);
  }
  SUBCASE("an unknown node id and a classic frame on a state id") {
    REQUIRE(cansend(env.names[0], "20F##1" + std::string(32, '0')) == 0);
    run.rig().expectForeignFrameAtController(0);
    REQUIRE(cansend(env.names[0], "202#1122334455667788") == 0);
    run.rig().expectForeignFrameAtController(0);
    run.step();
    CHECK(run.bc(0).unknown_id == 1);
    CHECK(run.jc(joint).malformed == before.malformed + 1);
  }
  SUBCASE("a foreign identifier outside the state block") {
    REQUIRE(cansend(env.names[0], "7FF##1" + std::string(32, '0')) == 0);
    usleep(100'000);
    run.step();
    CHECK(run.rig().unexpectedAtController(0) == 0);  // the kernel filter kept it out
    CHECK(run.bc(0).unknown_id == 0);
  }
  SUBCASE("error frames: error-passive, back to error-active") {
    REQUIRE(cansend(env.names[2], "20000004#0020000000000000") == 0);  // CAN_ERR_CRTL, TX passive
    run.rig().expectForeignFrameAtController(2);
    run.step();
    CHECK(run.engine().busState(2) == BusState::kErrorPassive);
    REQUIRE(cansend(env.names[2], "20000004#0040000000000000") == 0);  // CAN_ERR_CRTL_ACTIVE
    run.rig().expectForeignFrameAtController(2);
    run.step();
    CHECK(run.engine().busState(2) == BusState::kActive);
    CHECK(run.bc(2).error_frames == 2);
  }
  SUBCASE("a corrupted command frame toward the joints") {
    REQUIRE(cansend(env.names[1], "101##1" + std::string(96, 'A')) == 0);
    run.rig().expectForeignFrameAtJoints(1);
    run.step();
    CHECK(run.rig().emulatorBus(1).counters().crc_errors == 1);
  }
  run.steps(3);
  CHECK(run.allHealthy());
  CHECK(run.jc(joint).lost == before.lost);
  run.checkInvariants();
}

}  // namespace wbc::test
