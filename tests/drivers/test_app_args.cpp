// The command lines of wbc_board and wbc_joint_emulator (board_args.hpp, emulator_args.hpp):
// GIVEN a bad option WHEN parsed THEN kError and a message naming it and its range; GIVEN good
// ones THEN the values, exactly. Pure parsing, no sockets: runs on every target.
#include <doctest/doctest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "board_args.hpp"
#include "emulator_args.hpp"

using wbc::apps::ArgsMessage;
using wbc::apps::ArgsStatus;

namespace {

struct Argv {
  explicit Argv(std::vector<std::string> args) : strings(std::move(args)) {
    strings.insert(strings.begin(), "prog");
    for (auto& s : strings) pointers.push_back(s.data());
  }
  int argc() const { return static_cast<int>(pointers.size()); }
  char** argv() { return pointers.data(); }
  std::vector<std::string> strings;
  std::vector<char*> pointers;
};

ArgsStatus board(std::vector<std::string> args, wbc::apps::BoardOptions& opt, std::string& message) {
  Argv a(std::move(args));
  ArgsMessage msg;
  const ArgsStatus s = wbc::apps::parseBoardArgs(a.argc(), a.argv(), opt, msg);
  message = msg.text;
  return s;
}

ArgsStatus emulator(std::vector<std::string> args, wbc::apps::EmulatorOptions& opt, std::string& message) {
  Argv a(std::move(args));
  ArgsMessage msg;
  const ArgsStatus s = wbc::apps::parseEmulatorArgs(a.argc(), a.argv(), opt, msg);
  message = msg.text;
  return s;
}

struct NoEnv {  // the defaults, not the caller's $WBC_VCAN_IFACES
  NoEnv() {
    const char* v = std::getenv("WBC_VCAN_IFACES");
    if (v != nullptr) saved = v, had = true;
    unsetenv("WBC_VCAN_IFACES");
  }
  ~NoEnv() {
    if (had) setenv("WBC_VCAN_IFACES", saved.c_str(), 1);
  }
  std::string saved;
  bool had = false;
};

}  // namespace

TEST_CASE("GIVEN strict number grammars WHEN given odd text THEN only plain decimal numbers pass") {
  for (const char* ok : {"0", "-3", "+7", "12345"}) CHECK(wbc::apps::isDecimalInteger(ok));
  for (const char* bad : {"", "-", "0x10", "2.9", " 5", "5 ", "1e3", "five"}) CHECK_FALSE(wbc::apps::isDecimalInteger(bad));
  for (const char* ok : {"0", "1.", ".5", "-2.5e-3", "1E9", "+4"}) CHECK(wbc::apps::isDecimalNumber(ok));
  for (const char* bad : {"", ".", "inf", "nan", "-inf", "0x1p3", "1e", "1e+", "3,5", "1.2.3", "4 "})
    CHECK_FALSE(wbc::apps::isDecimalNumber(bad));
}

TEST_CASE("GIVEN wbc_board's options WHEN valid THEN parsed exactly; --help is kHelp") {
  NoEnv no_env;
  static wbc::apps::BoardOptions opt;
  std::string msg;
  REQUIRE(board({}, opt, msg) == ArgsStatus::kOk);
  CHECK(std::string(opt.ifaces[3]) == "wbcvcan3");
  CHECK(opt.loop.max_cycles == 0);
  REQUIRE(board({"--ifaces", "can0,can1,can2,can3", "--cycles", "5000", "--period-us", "10000", "--fifo", "80", "--cpu", "1",
                 "--lock-memory", "--kp", "12.5", "--kd", "0.5", "--auto-reenable-cycles", "300", "--max-overruns", "7"},
                opt, msg) == ArgsStatus::kOk);
  CHECK(std::string(opt.ifaces[0]) == "can0");
  CHECK(std::string(opt.ifaces[3]) == "can3");
  CHECK(opt.loop.max_cycles == 5000);
  CHECK(opt.loop.period_ns == 10'000'000);
  CHECK(opt.loop.fifo_priority == 80);
  CHECK(opt.loop.cpu == 1);
  CHECK(opt.loop.lock_memory);
  CHECK(opt.hold.stiffness_Nm_per_rad == 12.5);
  CHECK(opt.hold.damping_Nm_s_per_rad == 0.5);
  CHECK(opt.hold.auto_reenable_cycles == 300);
  CHECK(opt.loop.max_consecutive_overruns == 7);
  CHECK(board({"--help"}, opt, msg) == ArgsStatus::kHelp);
  CHECK(board({"--cycles", "1", "-h"}, opt, msg) == ArgsStatus::kHelp);
}

TEST_CASE("GIVEN the firmware's options (timed commands, startup timeout, control FIFO, budget) WHEN valid THEN parsed "
          "exactly, the timed commands in time order") {
  NoEnv no_env;
  static wbc::apps::BoardOptions opt;
  std::string msg;
  REQUIRE(board({"--at", "3000:com:0,0,-0.02,1.5", "--at", "500:balance", "--at", "3000:stop", "--startup-timeout-cycles",
                 "123", "--control", "/tmp/wbc.ctl", "--budget", "--at", "100:loadshare:0.25,0", "--ft-sees-foot-mass"},
                opt, msg) == ArgsStatus::kOk);
  CHECK(opt.hold.startup_timeout_cycles == 123);
  CHECK(std::string(opt.control_path) == "/tmp/wbc.ctl");
  CHECK(opt.budget);
  CHECK(opt.ft_sees_foot_mass);
  REQUIRE(opt.mission.count == 4);
  using wbc::board::CommandKind;
  CHECK(opt.mission.items[0].kind == CommandKind::kLoadShare);
  CHECK(opt.mission.items[0].at_ns == 100'000'000u);
  CHECK(opt.mission.items[0].v[0] == 0.25);
  CHECK(opt.mission.items[0].duration_s == 0.0);
  CHECK(opt.mission.items[1].kind == CommandKind::kBalance);
  CHECK(opt.mission.items[2].kind == CommandKind::kComMove);  // equal times keep their order
  CHECK(opt.mission.items[2].v[2] == -0.02);
  CHECK(opt.mission.items[2].duration_s == 1.5);
  CHECK(opt.mission.items[3].kind == CommandKind::kStop);
  CHECK(opt.mission.items[3].at_ns == 3'000'000'000u);
  CHECK(opt.stall_cycle == -1);  // no stall unless asked
  REQUIRE(board({"--stall", "0:600"}, opt, msg) == ArgsStatus::kOk);
  CHECK(opt.stall_cycle == 0);
  CHECK(opt.stall_ms == 600u);
  REQUIRE(board({"--at", "0:grasp:3,0,0,0,0.1,0.1,0.1,0,0,0,0.5"}, opt, msg) == ArgsStatus::kOk);
  CHECK(opt.mission.items[0].kind == CommandKind::kGrasp);
  CHECK(opt.mission.items[0].v[4] == 0.1);
  CHECK(opt.mission.items[0].duration_s == 0.5);
}

TEST_CASE("GIVEN a bad timed command or firmware option WHEN parsed THEN kError naming it") {
  NoEnv no_env;
  struct Case {
    std::vector<std::string> args;
    const char* message;
  };
  const Case cases[] = {
      {{"--at", "balance"}, "--at 'balance': expected MS:COMMAND[:ARGS]"},
      {{"--at", ":balance"}, "--at ':balance': expected a time in ms before the ':'"},
      {{"--at", "x:balance"}, "--at 'x': not an integer"},
      {{"--at", "-5:balance"}, "--at '-5': out of range"},
      {{"--at", "10:jump"}, "--at '10:jump': unknown command 'jump'"},
      {{"--at", "10:averyveryverylongcommand"}, "--at '10:averyveryverylongcommand': unknown command"},
      {{"--at", "10:com:1,2"}, "--at '10:com:1,2': com takes 4 numbers, 2 given"},
      {{"--at", "10:com:1,2,3,4,5"}, "--at '10:com:1,2,3,4,5': com takes 4 numbers"},
      {{"--at", "10:com:1,,3,4"}, "--at '10:com:1,,3,4': com takes 4 numbers"},
      {{"--at", "10:com:1,2,nan,4"}, "--at 'nan': not a finite decimal number"},
      {{"--at", "10:com:0,0,0,-1"}, "--at '10:com:0,0,0,-1': the duration must be >= 0 s"},
      {{"--at", "10:balance:1"}, "--at '10:balance:1': balance takes 0 numbers"},
      {{"--startup-timeout-cycles", "0"}, "--startup-timeout-cycles '0': out of range"},
      {{"--control", ""}, "--control '': a path of 1..107 characters"},
      {{"--budget", "yes"}, "unexpected argument 'yes'"},
      {{"--ft-sees-foot-mass", "1"}, "unexpected argument '1'"},
      {{"--stall", "600"}, "--stall '600': expected CYCLE:MS"},
      {{"--stall", ":600"}, "--stall ':600': expected CYCLE:MS"},
      {{"--stall", "-1:600"}, "--stall '-1': out of range"},
      {{"--stall", "0:0"}, "--stall '0': out of range; must be an integer in [1, 60000] ms"},
      {{"--stall", "0:x"}, "--stall 'x': not an integer"},
      {{"--stall", "123456789012345678901234:5"}, "--stall '123456789012345678901234:5': expected CYCLE:MS"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.args[1]);
    static wbc::apps::BoardOptions opt;
    std::string msg;
    CHECK(board(c.args, opt, msg) == ArgsStatus::kError);
    CAPTURE(msg);
    CHECK(msg.find(c.message) != std::string::npos);
  }
  // More than 32 timed commands.
  std::vector<std::string> many;
  for (int i = 0; i < 33; ++i) {
    many.push_back("--at");
    many.push_back(std::to_string(i) + ":damp");
  }
  static wbc::apps::BoardOptions opt;
  std::string msg;
  CHECK(board(many, opt, msg) == ArgsStatus::kError);
  CHECK(msg.find("more than 32 timed commands") != std::string::npos);
}

TEST_CASE("GIVEN a bad wbc_board option WHEN parsed THEN kError naming the option and its range") {
  NoEnv no_env;
  struct Case {
    std::vector<std::string> args;
    const char* message;
  };
  const Case cases[] = {
      {{"--kp", "inf"}, "--kp 'inf': not a finite decimal number; must be in [0, 10000] N m/rad"},
      {{"--kd", "inf"}, "--kd 'inf': not a finite decimal number; must be in [0, 50] N m s/rad"},
      {{"--kd", "51"}, "--kd '51': out of range; must be in [0, 50] N m s/rad"},
      {{"--cycles", "12345678901234567890123"}, "--cycles '12345678901234567890123': out of range; must be an integer in [0, 1000000000000] cycles"},
      {{"--cycles", "-1"}, "--cycles '-1': out of range"},
      {{"--period-us", "99"}, "--period-us '99': out of range; must be an integer in [100, 100000] us"},
      {{"--fifo", "0x10"}, "--fifo '0x10': not an integer; must be an integer in [0, 99]"},
      {{"--cpu", "1024"}, "--cpu '1024': out of range; must be an integer in [0, 1023]"},
      {{"--ifaces", "a,b,c,d,e"}, "--ifaces 'a,b,c,d,e': 5 interfaces given; the robot has exactly 4 joint buses, one interface each"},
      {{"--ifaces", "a,b,c,d,e,f,g"}, "--ifaces 'a,b,c,d,e,f,g': 7 names; at most 5"},
      {{"--ifaces", "can0,can1,can2,abcdefghijklmnop"}, "name 'abcdefghijklmnop' has 16 characters; an interface name has at most 15"},
      {{"--ifaces", "can0,"}, "--ifaces 'can0,': empty name in the list"},
      {{"--lock-memory", "yes"}, "unexpected argument 'yes'"},
      {{"--kp"}, "option --kp needs a value"},
      {{"--verbose"}, "unknown option '--verbose'"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.args[0]);
    static wbc::apps::BoardOptions opt;
    std::string msg;
    CHECK(board(c.args, opt, msg) == ArgsStatus::kError);
    CAPTURE(msg);
    CHECK(msg.find(c.message) != std::string::npos);
  }
}

TEST_CASE("GIVEN $WBC_VCAN_IFACES WHEN wbc_board takes its default interfaces THEN it must name exactly 4") {
  NoEnv no_env;
  static wbc::apps::BoardOptions opt;
  std::string msg;
  setenv("WBC_VCAN_IFACES", "v0,v1,v2,v3", 1);
  REQUIRE(board({}, opt, msg) == ArgsStatus::kOk);
  CHECK(std::string(opt.ifaces[2]) == "v2");
  setenv("WBC_VCAN_IFACES", "v0,v1,v2,v3,v4", 1);
  CHECK(board({}, opt, msg) == ArgsStatus::kError);
  CHECK(msg.find("WBC_VCAN_IFACES: 5 interfaces") != std::string::npos);
  CHECK(board({"--ifaces", "a,b,c,d"}, opt, msg) == ArgsStatus::kOk);  // --ifaces wins
  unsetenv("WBC_VCAN_IFACES");
}

TEST_CASE("GIVEN wbc_joint_emulator's options WHEN parsed THEN the values, or kError naming the option and its range") {
  NoEnv no_env;
  static wbc::apps::EmulatorOptions opt;
  std::string msg;
  REQUIRE(emulator({"--ifaces", "a,b", "--nodes", "3,8", "--duration-s", "2.5", "--period-us", "10000"}, opt, msg) ==
          ArgsStatus::kOk);
  CHECK(opt.num_buses == 2);
  CHECK(opt.nodes[0] == 3);
  CHECK(opt.nodes[1] == 8);
  CHECK(opt.duration_s == 2.5);
  CHECK(opt.period_ns == 10'000'000);
  CHECK_FALSE(opt.toro_sensors);  // 2 buses: joints only unless asked
  REQUIRE(emulator({}, opt, msg) == ArgsStatus::kOk);
  CHECK(opt.num_buses == 4);
  CHECK(opt.nodes[2] == 7);
  CHECK(opt.toro_sensors);  // the board's 4 buses: the IMU and F/T nodes are served
  REQUIRE(emulator({"--sensors", "none"}, opt, msg) == ArgsStatus::kOk);
  CHECK_FALSE(opt.toro_sensors);
  CHECK(emulator({"--help"}, opt, msg) == ArgsStatus::kHelp);
  struct Case {
    std::vector<std::string> args;
    const char* message;
  };
  const Case cases[] = {
      {{"--nodes", "9"}, "--nodes entry 1 '9': out of range; must be an integer in [1, 8] joints"},
      {{"--nodes", "6,0"}, "--nodes entry 2 '0': out of range"},
      {{"--nodes", "6,6,7,6,6"}, "--nodes '6,6,7,6,6': 5 entries for 4 interfaces"},
      {{"--duration-s", "-1"}, "--duration-s '-1': out of range; must be in [0, 10000000] s"},
      {{"--duration-s", "nan"}, "--duration-s 'nan': not a finite decimal number"},
      {{"--period-us", "5"}, "--period-us '5': out of range; must be an integer in [100, 100000] us"},
      {{"--ifaces", "a,b,c,d,e,f,g,h,i"}, "--ifaces 'a,b,c,d,e,f,g,h,i': 9 names; at most 8"},
      {{"--duration-s"}, "option --duration-s needs a value"},
      {{"--bogus", "1"}, "unknown option '--bogus'"},
      {{"--sensors", "imu"}, "--sensors 'imu': must be toro or none"},
      {{"--ifaces", "a,b", "--sensors", "toro"}, "--sensors toro: needs the 4 TORO-like buses"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.args[0]);
    CHECK(emulator(c.args, opt, msg) == ArgsStatus::kError);
    CAPTURE(msg);
    CHECK(msg.find(c.message) != std::string::npos);
  }
}
