/*
 * Arm semihosting for the bare-metal proof images, and the integer/double formatting that
 * replaces printf (newlib's printf allocates).
 *
 * On M-profile a semihosting call is BKPT 0xAB with the operation number in r0 and the
 * parameter (a value or a pointer to a parameter block) in r1; the result comes back in r0.
 * QEMU serves it when started with -semihosting-config enable=on,target=native.
 *
 * Exit: on AArch32, SYS_EXIT (0x18) takes the reason code itself in r1 and QEMU maps
 * ADP_Stopped_ApplicationExit to host exit status 0 and every other reason to 1: it cannot
 * carry a status. SYS_EXIT_EXTENDED (0x20, semihosting v2) takes a pointer to the block
 * {reason, subcode}; for reason ADP_Stopped_ApplicationExit QEMU exits with subcode as its
 * own exit status. bm_exit uses SYS_EXIT_EXTENDED and falls back to SYS_EXIT (0 or 1) if a
 * host ever returns from it.
 */
#include "bm_runtime.h"

#include <float.h>
#include <stdint.h>

enum {
  SYS_WRITE0 = 0x04,
  SYS_GET_CMDLINE = 0x15,
  SYS_EXIT = 0x18,
  SYS_EXIT_EXTENDED = 0x20
};
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u
#define ADP_STOPPED_RUN_TIME_ERROR_UNKNOWN 0x20023u

static uintptr_t semihost_call(uintptr_t op, uintptr_t arg) {
  register uintptr_t r0 __asm__("r0") = op;
  register uintptr_t r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

void bm_puts(const char* s) { (void)semihost_call(SYS_WRITE0, (uintptr_t)s); }

static size_t format_u64(char* out, uint64_t v) { /* out must hold 21 bytes */
  char rev[20];
  size_t n = 0;
  do {
    rev[n++] = (char)('0' + (int)(v % 10u));
    v /= 10u;
  } while (v != 0u && n < sizeof rev);
  for (size_t i = 0; i < n; ++i) out[i] = rev[n - 1u - i];
  out[n] = '\0';
  return n;
}

void bm_put_u32(uint32_t v) {
  char buf[24];
  (void)format_u64(buf, v);
  bm_puts(buf);
}

void bm_put_i32(int32_t v) {
  char buf[24];
  uint64_t mag = v < 0 ? (uint64_t)(-(int64_t)v) : (uint64_t)v;
  size_t off = 0;
  if (v < 0) buf[off++] = '-';
  (void)format_u64(buf + off, mag);
  bm_puts(buf);
}

void bm_put_hex32(uint32_t v) {
  static const char digits[] = "0123456789abcdef";
  char buf[11];
  buf[0] = '0';
  buf[1] = 'x';
  for (int i = 0; i < 8; ++i) buf[2 + i] = digits[(v >> (28 - 4 * i)) & 0xFu];
  buf[10] = '\0';
  bm_puts(buf);
}

static size_t append(char* buf, size_t len, size_t at, const char* s) {
  while (*s != '\0' && at + 1u < len) buf[at++] = *s++;
  buf[at < len ? at : len - 1u] = '\0';
  return at;
}

size_t bm_format_f64(char* buf, size_t len, double v, int decimals) {
  if (len == 0u) return 0u;
  buf[0] = '\0';
  if (decimals < 0) decimals = 0;
  if (decimals > 9) decimals = 9;
  if (v != v) return append(buf, len, 0u, "nan");
  size_t at = 0u;
  if (v < 0.0) {
    at = append(buf, len, at, "-");
    v = -v;
  }
  if (v > DBL_MAX) return append(buf, len, at, "inf");
  if (v > 1.0e18) return append(buf, len, at, ">1e18");
  uint64_t scale = 1u;
  for (int i = 0; i < decimals; ++i) scale *= 10u;
  const double scaled = v * (double)scale + 0.5;
  if (scaled >= 1.8e19) return append(buf, len, at, ">1e18");
  const uint64_t fixed = (uint64_t)scaled;
  char digits[24];
  (void)format_u64(digits, fixed / scale);
  at = append(buf, len, at, digits);
  if (decimals > 0) {
    at = append(buf, len, at, ".");
    uint64_t frac = fixed % scale;
    char fd[10];
    for (int i = decimals - 1; i >= 0; --i) {
      fd[i] = (char)('0' + (int)(frac % 10u));
      frac /= 10u;
    }
    fd[decimals] = '\0';
    at = append(buf, len, at, fd);
  }
  return at;
}

size_t bm_format_sci(char* buf, size_t len, double v, int digits) {
  if (len == 0u) return 0u;
  buf[0] = '\0';
  if (v != v) return append(buf, len, 0u, "nan");
  size_t at = 0u;
  if (v < 0.0) {
    at = append(buf, len, at, "-");
    v = -v;
  }
  if (v > DBL_MAX) return append(buf, len, at, "inf");
  int exp10 = 0;
  if (v != 0.0) {
    while (v >= 10.0) {
      v /= 10.0;
      ++exp10;
    }
    while (v < 1.0) {
      v *= 10.0;
      --exp10;
    }
  }
  char mant[48];
  (void)bm_format_f64(mant, sizeof mant, v, digits);
  if (mant[0] == '1' && mant[1] == '0') { /* rounding carried to 10.xxx */
    v /= 10.0;
    ++exp10;
    (void)bm_format_f64(mant, sizeof mant, v, digits);
  }
  at = append(buf, len, at, mant);
  at = append(buf, len, at, exp10 < 0 ? "e-" : "e+");
  char e[24];
  (void)format_u64(e, (uint64_t)(exp10 < 0 ? -exp10 : exp10));
  if (exp10 > -10 && exp10 < 10) at = append(buf, len, at, "0");
  return append(buf, len, at, e);
}

void bm_put_sci(double v, int digits) {
  char buf[48];
  (void)bm_format_sci(buf, sizeof buf, v, digits);
  bm_puts(buf);
}

void bm_put_f64(double v, int decimals) {
  char buf[48];
  (void)bm_format_f64(buf, sizeof buf, v, decimals);
  bm_puts(buf);
}

size_t bm_cmdline_args(char* buf, size_t len) {
  if (len == 0u) return 0u;
  buf[0] = '\0';
  /* The whole command line, image path included: QEMU fails the call (r0 = -1) if it does
   * not fit, so the buffer is generous. */
  static char line[512];
  /* Parameter block: {buffer, length}; on success r0 = 0 and length is updated. */
  volatile uintptr_t block[2] = {(uintptr_t)line, (uintptr_t)(sizeof line - 1u)};
  if (semihost_call(SYS_GET_CMDLINE, (uintptr_t)block) != 0u) return 0u;
  size_t n = (size_t)block[1];
  if (n >= sizeof line) n = sizeof line - 1u;
  line[n] = '\0';
  /* QEMU builds the command line as "<image> <-append text>": drop argv[0]. */
  size_t i = 0u;
  while (i < n && line[i] != ' ') ++i;
  while (i < n && line[i] == ' ') ++i;
  size_t out = 0u;
  while (i < n && out + 1u < len) buf[out++] = line[i++];
  while (out > 0u && buf[out - 1u] == ' ') --out;
  buf[out] = '\0';
  return out;
}

__attribute__((noreturn)) static void semihost_exit(int status) {
  volatile uintptr_t block[2] = {ADP_STOPPED_APPLICATION_EXIT, (uintptr_t)(uint32_t)status};
  (void)semihost_call(SYS_EXIT_EXTENDED, (uintptr_t)block);
  /* Only reached on a host without SYS_EXIT_EXTENDED: SYS_EXIT gives 0 or 1. */
  (void)semihost_call(SYS_EXIT, status == 0 ? ADP_STOPPED_APPLICATION_EXIT
                                            : ADP_STOPPED_RUN_TIME_ERROR_UNKNOWN);
  for (;;) __asm__ volatile("wfi");
}

void bm_fail(const char* what, int status) {
  bm_puts(what);
  semihost_exit(status);
}

void bm_exit(int status) {
  bm_puts("stack high-water: ");
  bm_put_u32(bm_stack_high_water_bytes());
  bm_puts(" of ");
  bm_put_u32(bm_stack_size_bytes());
  bm_puts(" bytes\n");
  if (bm_stack_overflowed()) {
    bm_puts("STACK OVERFLOW: the lowest stack word was overwritten\n");
    if (status == 0) status = BM_EXIT_STACK_OVERFLOW;
  }
  bm_puts("exit status: ");
  bm_put_i32(status);
  bm_puts("\n");
  semihost_exit(status);
}
