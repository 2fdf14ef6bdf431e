// Runs a fuzz target over every file of the given directories (the saved corpus), without
// libFuzzer: a regression test that builds with any compiler (gcc here, under ASan/UBSan in the
// host-debug preset). Exit 0 if every input ran; a broken invariant aborts.
#include <dirent.h>

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  std::size_t files = 0;
  for (int a = 1; a < argc; ++a) {
    DIR* dir = opendir(argv[a]);
    if (dir == nullptr) {
      std::fprintf(stderr, "cannot open corpus folder %s\n", argv[a]);
      return 1;
    }
    while (dirent* e = readdir(dir)) {
      if (e->d_name[0] == '.') continue;
      const std::string path = std::string(argv[a]) + "/" + e->d_name;
      FILE* f = std::fopen(path.c_str(), "rb");
      if (f == nullptr) continue;
      std::vector<std::uint8_t> buf;
      std::uint8_t chunk[4096];
      for (std::size_t n; (n = std::fread(chunk, 1, sizeof(chunk), f)) > 0;) buf.insert(buf.end(), chunk, chunk + n);
      std::fclose(f);
      LLVMFuzzerTestOneInput(buf.data(), buf.size());
      ++files;
    }
    closedir(dir);
  }
  std::printf("replayed %zu corpus inputs\n", files);
  return files > 0 ? 0 : 1;
}
